#pragma once
// The JSON "volume" section shared by `molmesh mesh` and `molmesh quality`: counts, regions,
// boundaries, quality statistics with histograms (paper Fig. 13) and the invariant checks.

#include <nlohmann/json.hpp>
#include <vector>

#include "mesher/tetmesh/tet_mesh.hpp"
#include "mesher/tetmesh/tet_quality.hpp"

namespace molmesh::cli {

// volume.{vertices, tetrahedra, regions.<name>.{tetrahedra, volume_A3},
// boundaries.<name>.{id, faces, area_A2}, quality.{...}, checks.{...}}.
nlohmann::json volume_section(const TetMesh& mesh, const std::vector<TetQuality>& qualities, int threads);

// A quality summary's figures with its histograms (the "quality" object of the volume section).
nlohmann::json quality_json(const QualitySummary& summary);

// One line per fact, for the terminal.
void print_volume_summary(const nlohmann::json& volume);

}  // namespace molmesh::cli
