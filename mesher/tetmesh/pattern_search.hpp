#pragma once
// Moving one vertex to a better place by compass (pattern) search, as the improvement's
// optimisation of slivers and the placement's untangling both do, and the point that would make
// a tetrahedron regular over one of its faces, the search's extra direction.

#include <Eigen/Core>
#include <array>
#include <vector>

namespace molmesh {

// Where corner k of tetrahedron `corners` would make it regular over the opposite face: the
// face's centroid plus its unit normal, on the side that orients the tetrahedron positively
// wherever corner k is now, times a regular tetrahedron's height for the face's mean edge.
Eigen::Vector3d positive_regular_apex(const std::array<Eigen::Vector3d, 4>& corners, int k);

// The axes both ways, then the cube's eight diagonals, as unit vectors.
const std::vector<Eigen::Vector3d>& axis_and_diagonal_directions();

// Pattern search from `start`. Step lengths go from first_step, halving while at least
// last_step; at each length up to 16 moves, each to the first point best + step * d that
// improves(point) accepts, for d along axis_and_diagonal_directions() and then towards
// goal(best) where that differs from best. improves(point) compares the point with the best so
// far and, when it returns true, takes it as the new best. Returns the best point.
template <class Goal, class Improves>
Eigen::Vector3d pattern_search(const Eigen::Vector3d& start, double first_step, double last_step, Goal goal,
                               Improves improves) {
  std::vector<Eigen::Vector3d> directions = axis_and_diagonal_directions();
  const std::size_t fixed_directions = directions.size();
  Eigen::Vector3d best = start;
  for (double step = first_step; step >= last_step; step *= 0.5)
    for (int iteration = 0; iteration < 16; ++iteration) {
      const Eigen::Vector3d towards = goal(best) - best;
      directions.resize(fixed_directions);
      if (towards.norm() > 0.0) directions.push_back(towards.normalized());
      bool moved = false;
      for (const Eigen::Vector3d& direction : directions) {
        const Eigen::Vector3d point = best + step * direction;
        if (improves(point)) {
          best = point;
          moved = true;
          break;
        }
      }
      if (!moved) break;
    }
  return best;
}

}  // namespace molmesh
