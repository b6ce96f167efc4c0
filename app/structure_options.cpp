#include "structure_options.hpp"

#include "mesher/molecule/coarse_grain.hpp"

namespace molmesh::cli {

Molecule StructureInput::read() const {
  ReadOptions read_options = options;
  read_options.format = parse_structure_format(format);
  const int residues_per_bead = parse_coarse_grain_level(coarse_grain);  // checked before reading
  const Molecule molecule = read_structure(path, read_options);
  return residues_per_bead == 0 ? molecule : residue_beads(molecule, residues_per_bead);
}

void add_structure_options(CLI::App& command, StructureInput& input) {
  command.add_option("INPUT", input.path, "Structure file: PDB, PQR or mmCIF, optionally .gz")
      ->required();
  command.add_option("--format", input.format, "Input format: auto (from the extension), pdb, pqr, mmcif")
      ->capture_default_str();
  command.add_option("--model-number", input.options.model, "Model to read from multi-model files (1-based)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  command.add_flag("--drop-water", input.options.drop_water, "Leave out water molecules");
  command.add_flag("--drop-hydrogens", input.options.drop_hydrogens, "Leave out hydrogen atoms");
  command.add_flag("--drop-hetatm", input.options.drop_hetatm, "Leave out HETATM records");
  command.add_option("--chains", input.options.chains, "Keep only these chains (e.g. --chains A B)");
  command.add_option("--coarse-grain", input.coarse_grain,
                     "Representation for large assemblies: atoms, residues (one bead per residue) or residues:N "
                     "(one per N consecutive residues of a chain); choose C for the beads (--probe or --C)")
      ->capture_default_str();
}

}  // namespace molmesh::cli
