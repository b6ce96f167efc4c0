#pragma once
// Expectations shared by the tetrahedral-mesh tests.

#include <gtest/gtest.h>

#include "mesher/tetmesh/tet_mesh.hpp"

namespace molmesh::testing {

// `after` has the regions of `before` with the same tetrahedron counts and volumes (to 1e-9),
// and the same number of faces per boundary id: what a renumbering, a split and merge or a
// file round trip must keep.
inline void expect_same_regions_and_boundaries(const TetMesh& before, const TetMesh& after) {
  const auto regions_before = region_summaries(before), regions_after = region_summaries(after);
  for (const auto& [region, summary] : regions_before) {
    EXPECT_EQ(regions_after.at(region).tetrahedra, summary.tetrahedra);
    EXPECT_NEAR(regions_after.at(region).volume, summary.volume, 1e-9 * summary.volume);
  }
  const auto faces_before = boundary_summaries(before), faces_after = boundary_summaries(after);
  for (const auto& [id, summary] : faces_before) EXPECT_EQ(faces_after.at(id).faces, summary.faces) << id;
}

}  // namespace molmesh::testing
