#pragma once
// PDB and mmCIF atoms through gemmi (internal to mesher/molecule; use read_structure.hpp).
// Numbers gemmi would read unchecked are validated first, so errors name the line.

#include <string>
#include <vector>

#include "mesher/molecule/molecule.hpp"

namespace molmesh {

// Atoms of model `model` (1-based) of PDB / mmCIF text, alternate locations resolved.
// Radii and charges are left 0. Throws InputError naming `source`.
std::vector<Atom> read_pdb_atoms(const std::string& text, const std::string& source, int model);
std::vector<Atom> read_mmcif_atoms(const std::string& text, const std::string& source, int model);

}  // namespace molmesh
