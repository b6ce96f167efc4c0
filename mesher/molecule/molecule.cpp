#include "mesher/molecule/molecule.hpp"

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

}  // namespace molmesh
