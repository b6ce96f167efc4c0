#pragma once
// Which atom each surface point belongs to, by the power-distance classification of paper
// eq. 10: the atom minimising |x - x_i|^2 - r_i^2 (for the Gaussian with one C, the atom whose
// term dominates G at x). Gives every surface vertex its atom, and so its residue and chain.

#include <vector>

#include "mesher/molecule/molecule.hpp"
#include "mesher/surface/triangle_mesh.hpp"

namespace molmesh {

// Index into molecule.atoms of each point's atom (among atoms with volume); ties go to the
// lower index. Deterministic; parallel over points.
std::vector<std::size_t> owning_atoms(const Molecule& molecule, const std::vector<Eigen::Vector3d>& points,
                                      int threads);

}  // namespace molmesh
