#include "mesher/molecule/molecule.hpp"

#include "mesher/core/error.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <string_view>

namespace molmesh {

namespace {

// Names used for water by the PDB (HOH, DOD), by force fields and MD packages (WAT, TIP3,
// SPC, SOL, ...) and by pdb2pqr.
constexpr std::array<std::string_view, 15> water_residue_names = {
    "HOH",  "DOD",  "D2O", "H2O", "WAT", "SOL", "TIP", "TIP3",
    "TIP4", "TIP5", "T3P", "T4P", "T5P", "SPC", "SPCE"};

std::string upper_case(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  return text;
}

}  // namespace

bool is_water_residue(const std::string& residue_name) {
  const std::string name = upper_case(residue_name);
  return std::find(water_residue_names.begin(), water_residue_names.end(), name) !=
         water_residue_names.end();
}

bool is_hydrogen(const Atom& atom) { return atom.element == "H" || atom.element == "D"; }

std::string describe_atom(const Atom& atom) {
  std::string text = "atom " + std::to_string(atom.serial) + " '" + atom.name + "' in residue " +
                     atom.residue_name + " " + std::to_string(atom.residue_number);
  if (atom.insertion_code != ' ') text += atom.insertion_code;
  if (!atom.chain.empty()) text += " of chain " + atom.chain;
  return text;
}

std::vector<std::size_t> atoms_with_volume(const Molecule& molecule) {
  std::vector<std::size_t> indices;
  for (std::size_t n = 0; n < molecule.atoms.size(); ++n)
    if (molecule.atoms[n].radius > 0.0) indices.push_back(n);
  if (indices.empty())
    throw InputError(molecule.source + ": no atom has a positive radius, so there is no volume to "
                     "model; check the radius column (PQR) or the element names (PDB/mmCIF)");
  return indices;
}

}  // namespace molmesh
