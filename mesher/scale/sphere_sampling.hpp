#pragma once
// Nearly uniform point sets on the unit sphere: vertices of a subdivided icosahedron.
// Level L has 10 * 4^L + 2 points (12, 42, 162, 642, ...). Used to sample atom spheres for the
// surface error metrics of paper section 3, where every point stands for an equal share of
// its sphere's area.

#include <Eigen/Core>
#include <vector>

namespace molmesh {

// Unit vectors of the level-`level` icosphere, level in [0, 6].
std::vector<Eigen::Vector3d> icosphere_points(int level);

}  // namespace molmesh
