#pragma once
// Self-intersections of a triangle mesh: pairs of triangles that meet other than along the
// edge or vertex they share. Orientation tests in double precision decide, so configurations
// degenerate to rounding (exactly coplanar contacts) are not reported.

#include <cstddef>
#include <utility>
#include <vector>

#include "mesher/surface/triangle_mesh.hpp"

namespace molmesh {

// Indices of intersecting triangle pairs (first < second), in increasing order; at most
// `max_pairs` are listed. The same for any thread count.
std::vector<std::pair<std::size_t, std::size_t>> self_intersections(const TriangleMesh& mesh,
                                                                    std::size_t max_pairs = 1000, int threads = 1);

// The intersecting pairs, as above and all of them, that hold a triangle f with involved[f] != 0
// (one flag per triangle). Where few are involved, much faster than searching every pair: it
// tells what moving a few vertices changed.
std::vector<std::pair<std::size_t, std::size_t>> self_intersections_involving(const TriangleMesh& mesh,
                                                                              const std::vector<char>& involved,
                                                                              int threads = 1);

}  // namespace molmesh
