#pragma once
// Points on a volume model's level set, as dual contouring places them (paper section 4.1):
// the crossing of a sign-change edge with its normal, the minimiser of the quadratic error
// function of eq. 15 over a cell's crossings, and the projection of a point onto the level set.
// The surface contouring and the octree volume mesher share them, so both place a cell's vertex
// the same way.

#include <Eigen/Core>
#include <vector>

#include "mesher/volume/implicit_model.hpp"

namespace molmesh {

struct Crossing {
  Eigen::Vector3d point;
  Eigen::Vector3d normal;  // unit, outward (down the level function's gradient)
};

// The crossing of the level set on a sign-change edge from `inside` to `outside` (level > 0 at
// `inside`), by bisection safeguarding Newton steps along the edge.
Crossing edge_crossing(const ImplicitModel& model, const Eigen::Vector3d& inside, const Eigen::Vector3d& outside);

// Mean of the crossings' points (at least one).
Eigen::Vector3d mass_point(const std::vector<Crossing>& crossings);

// Minimiser of sum (n_i . (x - p_i))^2 (eq. 15) through an SVD truncated below `cutoff` times
// the largest singular value, relative to the mass point of the crossings; the mass point itself
// where the minimiser leaves the cube [lower, lower + h]^3.
Eigen::Vector3d qef_minimiser(const std::vector<Crossing>& crossings, const Eigen::Vector3d& lower, double h,
                              double cutoff);

// Newton steps along the gradient from `start` onto level = 0, within about `h` of it (a
// bracketing bisection along the start's gradient line where Newton wanders off); `start` where
// neither finds the level set.
Eigen::Vector3d project_onto_level_set(const ImplicitModel& model, const Eigen::Vector3d& start, double h);

}  // namespace molmesh
