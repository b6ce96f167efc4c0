#pragma once
// Quality of tetrahedra: dihedral angles, the Joe-Liu parameter (the metric of paper Fig. 13),
// radius ratio and edge ratio, per element and summarised with histograms.
//
// For a tetrahedron of volume V, edge lengths l_ij, inradius r and circumradius R:
//   Joe-Liu     12 (3V)^(2/3) / sum l_ij^2   in [0, 1], 1 for the regular tetrahedron;
//   radius ratio 3 r / R                      in [0, 1], 1 for the regular tetrahedron;
//   edge ratio   longest / shortest edge      >= 1.
// Inverted elements (V < 0) get Joe-Liu and radius ratio 0 in the summary, and count as inverted.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "mesher/tetmesh/tet_mesh.hpp"

namespace molmesh {

struct TetQuality {
  // The 10-degree bins (0 to 17) of the dihedral angles at the six edges, for the histogram: a
  // byte each where the angles would take 48 bytes, in a record kept for every tetrahedron of a
  // mesh (tet_qualities) or of a chunk of one (mesh_qualities).
  static constexpr int dihedral_bins = 18;
  std::array<std::uint8_t, 6> dihedral_bin{};
  double volume = 0.0;             // signed, Å^3
  double min_dihedral_deg = 0.0;
  double max_dihedral_deg = 0.0;
  double joe_liu = 0.0;
  double radius_ratio = 0.0;
  double edge_ratio = 0.0;
};

// The Joe-Liu parameter 12 (3 V)^(2/3) / sum of squared edge lengths (1 for a regular
// tetrahedron), from the volume V >= 0 and that sum. (The improvement ranks tetrahedra by its
// cube, which orders them the same way at less cost.)
double joe_liu_parameter(double volume, double sum_squared_edges);

TetQuality tet_quality(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                       const Eigen::Vector3d& d);
// The same for tetrahedron `tet` (corner indices) of `mesh`.
TetQuality tet_quality(const TetMesh& mesh, const std::array<int, 4>& tet);

std::vector<TetQuality> tet_qualities(const TetMesh& mesh, int threads = 0);

// The tetrahedra of `mesh`, in increasing order, whose smallest dihedral angle is below bound_deg
// (tet_quality's min_dihedral_deg < bound_deg, flat and inverted ones included), without the
// other measures.
std::vector<int> tets_below_dihedral(const TetMesh& mesh, double bound_deg, int threads = 0);
// The same among the tetrahedra `among` (increasing), in their order.
std::vector<int> tets_below_dihedral(const TetMesh& mesh, double bound_deg, const std::vector<int>& among,
                                     int threads = 0);

struct QualitySummary {
  std::size_t tetrahedra = 0;
  std::size_t inverted = 0;    // volume < 0
  std::size_t degenerate = 0;  // volume 0
  double min_dihedral_deg = 0.0, max_dihedral_deg = 0.0;
  double min_joe_liu = 0.0, mean_joe_liu = 0.0;
  double min_radius_ratio = 0.0, mean_radius_ratio = 0.0;
  double max_edge_ratio = 0.0;
  double min_volume = 0.0, max_volume = 0.0;  // Å^3
  // Histograms over [0, 1] in `quality_bins` equal bins (Joe-Liu, radius ratio: the right-hand
  // plot of Fig. 13), and over [0, 180] degrees in 10-degree bins, every dihedral angle counted.
  static constexpr int quality_bins = 10;
  static constexpr int dihedral_bins = TetQuality::dihedral_bins;
  std::vector<std::size_t> joe_liu_histogram, radius_ratio_histogram, dihedral_histogram;
};

// The summary of the first `count` tetrahedra's qualities (of all by default).
QualitySummary summarize_quality(const std::vector<TetQuality>& qualities,
                                 std::size_t count = std::numeric_limits<std::size_t>::max());

// The summary of two sets of tetrahedra from theirs (means weighted by the counts).
QualitySummary combine_quality_summaries(const QualitySummary& a, const QualitySummary& b);

// What a viewer is shown of each tetrahedron, at its precision: the fields of a .vtu file.
struct TetQualityFields {
  float min_dihedral_deg = 0.0f, max_dihedral_deg = 0.0f, joe_liu = 0.0f, radius_ratio = 0.0f;
};

// A mesh's qualities as its report and its files use them: the summary of all its tetrahedra and
// of the first `prefix` of them, bitwise summarize_quality's, and every tetrahedron's fields.
// The qualities are worked out a chunk at a time, so 16 bytes per tetrahedron stay where
// tet_qualities keeps 56 (1.5 GB for 26.6 million tetrahedra).
struct MeshQualities {
  QualitySummary all, prefix;
  std::vector<TetQualityFields> fields;
};
MeshQualities mesh_qualities(const TetMesh& mesh, std::size_t prefix = 0, int threads = 0);

// The summary alone, bitwise summarize_quality(tet_qualities(mesh)), holding a chunk's qualities
// at a time instead of the whole mesh's.
QualitySummary summarize_mesh_quality(const TetMesh& mesh, int threads = 0);

}  // namespace molmesh
