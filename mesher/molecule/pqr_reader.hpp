#pragma once
// PQR atoms (internal to mesher/molecule; use read_structure.hpp).

#include <string>
#include <vector>

#include "mesher/molecule/molecule.hpp"

namespace molmesh {

// Atoms of model `model` (1-based) of PQR text: 10 fields (no chain, APBS) or 11 (with chain,
// pdb2pqr) per ATOM/HETATM record. Throws InputError naming `source` and the line.
std::vector<Atom> read_pqr_atoms(const std::string& text, const std::string& source, int model);

}  // namespace molmesh
