#pragma once
// The JSON "volume" section shared by `molmesh mesh` and `molmesh quality`: counts, regions,
// boundaries, quality statistics with histograms (paper Fig. 13) and the invariant checks.

#include <nlohmann/json.hpp>
#include <functional>
#include <vector>

#include "mesher/tetmesh/tet_mesh.hpp"
#include "mesher/tetmesh/tet_quality.hpp"

namespace molmesh::cli {

// The section and the qualities it summarises.
struct VolumeSection {
  nlohmann::json json;
  MeshQualities qualities;
};

// volume.{vertices, tetrahedra, regions.<name>.{tetrahedra, volume_A3},
// boundaries.<name>.{id, faces, area_A2}, quality.{...}, checks.{...}}. The checks run before the
// qualities are computed, so the checks' working memory and the qualities (16 bytes per
// tetrahedron) are never held at once: the peak of a large mesh's last stage. The qualities'
// `prefix` summary covers the first `summarized_prefix` tetrahedra. `beside`, if
// set, is called on the mesh on the calling thread while the section is worked out on another
// (for a writer of the mesh alone, such as Gmsh's, on one thread); its exception is rethrown once
// both have ended. `with_qualities`, if set, is called at the end of the section's own work, on
// its thread, when the mesh passes the checks (for a writer that needs the qualities).
using QualitiesCallback = std::function<void(const TetMesh&, const std::vector<TetQualityFields>&)>;
VolumeSection volume_section(const TetMesh& mesh, int threads, const std::function<void(const TetMesh&)>& beside = {},
                             const QualitiesCallback& with_qualities = {}, std::size_t summarized_prefix = 0);

// A quality summary's figures with its histograms (the "quality" object of the volume section).
nlohmann::json quality_json(const QualitySummary& summary);

// One line per fact, for the terminal.
void print_volume_summary(const nlohmann::json& volume);

}  // namespace molmesh::cli
