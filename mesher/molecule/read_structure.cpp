#include "mesher/molecule/read_structure.hpp"


#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string_view>

#include "mesher/core/error.hpp"
#include "mesher/core/text_file.hpp"
#include "mesher/molecule/gemmi_reader.hpp"
#include "mesher/molecule/pqr_reader.hpp"
#include "mesher/molecule/radii.hpp"
#include "mesher/molecule/text_fields.hpp"

namespace molmesh {

using namespace text;

namespace {

// ---------------------------------------------------------------------------------------------
// Checks and filters common to all formats

// The parsers check what they read line by line; this catches what only shows after parsing
// (mmCIF "?" coordinates become NaN inside gemmi) and guards every format alike.
// Far beyond any biomolecular assembly (a ribosome spans ~300 Å), and small enough that
// coordinate differences stay exact to well below 1e-6 Å.
constexpr double max_coordinate_magnitude = 1e6;  // Å

void check_atom_values(const Molecule& molecule) {
  for (const Atom& atom : molecule.atoms) {
    if (!atom.position.allFinite())
      throw InputError(molecule.source + ": " + describe_atom(atom) + " has a coordinate that is " +
                       "not a finite number");
    if (atom.position.cwiseAbs().maxCoeff() > max_coordinate_magnitude)
      throw InputError(molecule.source + ": " + describe_atom(atom) + " lies more than 1e6 Å from "
                       "the origin; coordinates must be in Å (is the file corrupt or in other units?)");
    if (!std::isfinite(atom.charge))
      throw InputError(molecule.source + ": " + describe_atom(atom) + " has a non-finite charge");
    if (!(atom.radius >= 0.0) || !std::isfinite(atom.radius))
      throw InputError(molecule.source + ": " + describe_atom(atom) + " has an invalid radius " +
                       std::to_string(atom.radius));
  }
}

std::string join(const std::vector<std::string>& items, const char* separator) {
  std::string text;
  for (const std::string& item : items) text += (text.empty() ? "" : separator) + item;
  return text;
}

std::vector<std::string> chains_in_order(const std::vector<Atom>& atoms) {
  std::vector<std::string> chains;
  for (const Atom& atom : atoms)
    if (std::find(chains.begin(), chains.end(), atom.chain) == chains.end())
      chains.push_back(atom.chain);
  return chains;
}

void check_requested_chains_exist(const Molecule& molecule, const ReadOptions& options) {
  const std::vector<std::string> present = chains_in_order(molecule.atoms);
  for (const std::string& wanted : options.chains) {
    if (std::find(present.begin(), present.end(), wanted) != present.end()) continue;
    const bool unnamed = present.empty() || (present.size() == 1 && present.front().empty());
    throw InputError(
        molecule.source + ": chain '" + wanted + "' was requested but is not in " + "the file; " +
        (unnamed ? std::string("the file has no chain ids, so select no chains")
                 : "the file has chain" + std::string(present.size() > 1 ? "s " : " ") +
                       join(present, ", ")));
  }
}

bool is_filtered_out(const Atom& atom, const ReadOptions& options) {
  if (options.drop_water && is_water_residue(atom.residue_name)) return true;
  if (options.drop_hydrogens && is_hydrogen(atom)) return true;
  if (options.drop_hetatm && atom.hetero) return true;
  return !options.chains.empty() && std::find(options.chains.begin(), options.chains.end(),
                                              atom.chain) == options.chains.end();
}

std::vector<std::string> active_filters(const ReadOptions& options) {
  std::vector<std::string> filters;
  if (options.drop_water) filters.push_back("dropping water");
  if (options.drop_hydrogens) filters.push_back("dropping hydrogens");
  if (options.drop_hetatm) filters.push_back("dropping HETATM records");
  if (!options.chains.empty())
    filters.push_back(std::string("keeping only chain") + (options.chains.size() > 1 ? "s " : " ") +
                      join(options.chains, " "));
  return filters;
}

void apply_filters(Molecule& molecule, const ReadOptions& options) {
  std::vector<Atom>& atoms = molecule.atoms;
  atoms.erase(std::remove_if(atoms.begin(), atoms.end(),
                             [&](const Atom& atom) { return is_filtered_out(atom, options); }),
              atoms.end());
}

const char* format_name(StructureFormat format) {
  switch (format) {
    case StructureFormat::pdb: return "PDB";
    case StructureFormat::pqr: return "PQR";
    case StructureFormat::mmcif: return "mmCIF";
    case StructureFormat::automatic: break;
  }
  return "structure";
}

InputError no_atoms_error(const std::string& source, StructureFormat format, const ReadOptions& options,
                          std::size_t atoms_before_filters) {
  const std::string model =
      options.model == 1 ? std::string() : " in model " + std::to_string(options.model);
  if (atoms_before_filters == 0)
    return InputError(source + ": no atoms (the file has no ATOM or HETATM records" + model +
                      "); is it a complete " + format_name(format) +
                      " file? If the name's extension misleads, give the format with --format");
  return InputError(source + ": no atoms (after " + join(active_filters(options), ", ") +
                    "; before them the file had " + plural(atoms_before_filters, "atom") + model +
                    "); relax the filters");
}

Molecule parse_structure(const std::string& text, const std::string& source, StructureFormat format,
                         int model) {
  Molecule molecule;
  molecule.source = source;
  switch (format) {
    case StructureFormat::pdb:
      molecule.atoms = read_pdb_atoms(text, source, model);
      break;
    case StructureFormat::mmcif:
      molecule.atoms = read_mmcif_atoms(text, source, model);
      break;
    case StructureFormat::pqr:
      molecule.atoms = read_pqr_atoms(text, source, model);
      molecule.has_charges = true;
      molecule.radii_source = "file";
      break;
    case StructureFormat::automatic:
      break;
  }
  return molecule;
}

void assign_radii_for(Molecule& molecule) {
  try {
    assign_table_radii(molecule);
  } catch (const InputError& error) {
    throw InputError(molecule.source + ": " + error.what());
  }
}

}  // namespace

StructureFormat parse_structure_format(const std::string& name) {
  const std::string lower = lower_case(name);
  if (lower == "auto") return StructureFormat::automatic;
  if (lower == "pdb") return StructureFormat::pdb;
  if (lower == "pqr") return StructureFormat::pqr;
  if (lower == "mmcif" || lower == "cif") return StructureFormat::mmcif;
  throw InputError("unknown structure format '" + name + "'; use pdb, pqr, mmcif (or cif) or auto");
}

StructureFormat format_from_file_name(const std::string& path) {
  std::string name = lower_case(path);
  if (ends_with(name, ".gz")) name.resize(name.size() - 3);
  if (ends_with(name, ".pdb") || ends_with(name, ".ent")) return StructureFormat::pdb;
  if (ends_with(name, ".pqr")) return StructureFormat::pqr;
  if (ends_with(name, ".cif") || ends_with(name, ".mmcif")) return StructureFormat::mmcif;
  throw InputError(path +
                   ": cannot tell the structure format from the file name; name it "
                   ".pdb, .ent, .pqr, .cif or .mmcif (optionally followed by .gz), or give the "
                   "format with --format pdb|pqr|mmcif");
}

Molecule read_structure(const std::string& path, const ReadOptions& options) {
  const StructureFormat format =
      options.format == StructureFormat::automatic ? format_from_file_name(path) : options.format;
  return read_structure_from_text(read_text_file(path), path, format, options);
}

Molecule read_structure_from_text(std::string text, const std::string& source,
                                  StructureFormat format, const ReadOptions& options) {
  if (format == StructureFormat::automatic)
    throw InputError(source +
                     ": the structure format must be given explicitly for text that "
                     "does not come from a named file");
  if (options.model < 1)
    throw InputError(source + ": model numbers start at 1, not " + std::to_string(options.model));

  normalize_line_endings(text);  // a no-op scan for text from read_text_file
  reject_nul_bytes(text, source, format_name(format));
  Molecule molecule = parse_structure(text, source, format, options.model);
  if (molecule.atoms.empty()) throw no_atoms_error(source, format, options, 0);
  check_atom_values(molecule);
  check_requested_chains_exist(molecule, options);

  const std::size_t atoms_before_filters = molecule.atoms.size();
  apply_filters(molecule, options);
  if (molecule.atoms.empty()) throw no_atoms_error(source, format, options, atoms_before_filters);

  // PQR files carry their own radii; the others take them from the table.
  if (format != StructureFormat::pqr) assign_radii_for(molecule);
  return molecule;
}

}  // namespace molmesh
