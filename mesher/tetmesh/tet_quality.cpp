#include "mesher/tetmesh/tet_quality.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "mesher/core/parallel.hpp"

namespace molmesh {

double joe_liu_parameter(double volume, double sum_squared_edges) {
  if (!(sum_squared_edges > 0.0)) return 0.0;
  return 12.0 * std::pow(3.0 * volume, 2.0 / 3.0) / sum_squared_edges;
}

namespace {

// The bin of `value` among `bins` equal bins over [0, 1], values outside in the end bins.
int histogram_bin(double value, int bins) { return std::clamp(int(value * bins), 0, bins - 1); }

// Unit normals of the faces of tetrahedron p (6 V = volume6) pointing out of it, and the faces'
// areas; face k is opposite corner k.
void outward_face_normals(const Eigen::Vector3d (&p)[4], double volume6, Eigen::Vector3d (&normal)[4],
                          double (&face_area)[4]) {
  static constexpr int face_corners[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d& u = p[face_corners[k][0]];
    const Eigen::Vector3d n = (p[face_corners[k][1]] - u).cross(p[face_corners[k][2]] - u);
    face_area[k] = 0.5 * n.norm();
    // For a positive tetrahedron these cross products point outward; for a negative one inward.
    normal[k] = volume6 >= 0.0 ? n : -n;
    if (face_area[k] > 0.0) normal[k] /= (2.0 * face_area[k]);
  }
}

}  // namespace

TetQuality tet_quality(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                       const Eigen::Vector3d& d) {
  TetQuality q;
  const Eigen::Vector3d p[4] = {a, b, c, d};
  const double volume6 = tet_volume6(a, b, c, d);
  q.volume = volume6 / 6.0;

  Eigen::Vector3d normal[4];
  double face_area[4];
  outward_face_normals(p, volume6, normal, face_area);
  // The dihedral angle at the edge shared by faces i and j is pi minus the angle between their
  // outward normals.
  q.min_dihedral_deg = 180.0;
  q.max_dihedral_deg = 0.0;
  int edge = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) {
      const double cosine = std::clamp(-normal[i].dot(normal[j]), -1.0, 1.0);
      const double angle = std::acos(cosine) * 180.0 / M_PI;
      q.dihedral_bin[std::size_t(edge++)] = std::uint8_t(histogram_bin(angle / 180.0, TetQuality::dihedral_bins));
      q.min_dihedral_deg = std::min(q.min_dihedral_deg, angle);
      q.max_dihedral_deg = std::max(q.max_dihedral_deg, angle);
    }

  double sum_l2 = 0.0, shortest = INFINITY, longest = 0.0;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) {
      const double l2 = (p[i] - p[j]).squaredNorm();
      sum_l2 += l2;
      shortest = std::min(shortest, std::sqrt(l2));
      longest = std::max(longest, std::sqrt(l2));
    }
  q.edge_ratio = shortest > 0.0 ? longest / shortest : INFINITY;
  const double volume = std::abs(q.volume);
  q.joe_liu = joe_liu_parameter(volume, sum_l2);

  // Inradius 3V / total area. Circumradius from the circumcentre solving 2 (p_i - a) . x = |p_i - a|^2.
  const double total_area = face_area[0] + face_area[1] + face_area[2] + face_area[3];
  const double inradius = total_area > 0.0 ? 3.0 * volume / total_area : 0.0;
  Eigen::Matrix3d m;
  Eigen::Vector3d rhs;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d e = p[i + 1] - a;
    m.row(i) = 2.0 * e.transpose();
    rhs[i] = e.squaredNorm();
  }
  const double determinant = m.determinant();
  if (volume > 0.0 && determinant != 0.0) {
    const double circumradius = m.inverse().operator*(rhs).norm();
    q.radius_ratio = circumradius > 0.0 ? std::min(1.0, 3.0 * inradius / circumradius) : 0.0;
  }
  if (volume6 <= 0.0) q.min_dihedral_deg = std::min(q.min_dihedral_deg, 0.0);
  return q;
}

TetQuality tet_quality(const TetMesh& mesh, const std::array<int, 4>& tet) {
  return tet_quality(mesh.vertices[std::size_t(tet[0])], mesh.vertices[std::size_t(tet[1])],
                     mesh.vertices[std::size_t(tet[2])], mesh.vertices[std::size_t(tet[3])]);
}

std::vector<TetQuality> tet_qualities(const TetMesh& mesh, int threads) {
  std::vector<TetQuality> qualities(mesh.tets.size());
  parallel_for_chunks(mesh.tets.size(), 8192, threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t t = begin; t < end; ++t) qualities[t] = tet_quality(mesh, mesh.tets[t]);
  });
  return qualities;
}

namespace {

// Whether tetrahedron t's smallest dihedral angle is below bound_deg (flat and inverted ones
// included), in the arithmetic of tet_quality's smallest angle, so both agree on the bound.
bool below_dihedral(const TetMesh& mesh, std::size_t t, double bound_deg) {
  const auto& tet = mesh.tets[t];
  const Eigen::Vector3d p[4] = {mesh.vertices[std::size_t(tet[0])], mesh.vertices[std::size_t(tet[1])],
                                mesh.vertices[std::size_t(tet[2])], mesh.vertices[std::size_t(tet[3])]};
  const double volume6 = tet_volume6(p[0], p[1], p[2], p[3]);
  if (volume6 <= 0.0) return true;
  Eigen::Vector3d normal[4];
  double face_area[4];
  outward_face_normals(p, volume6, normal, face_area);
  double max_cosine = -1.0;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) max_cosine = std::max(max_cosine, std::clamp(-normal[i].dot(normal[j]), -1.0, 1.0));
  return std::acos(max_cosine) * 180.0 / M_PI < bound_deg;
}

}  // namespace

std::vector<int> tets_below_dihedral(const TetMesh& mesh, double bound_deg, int threads) {
  std::vector<char> below(mesh.tets.size(), 0);
  parallel_for_chunks(mesh.tets.size(), 8192, threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t t = begin; t < end; ++t) below[t] = below_dihedral(mesh, t, bound_deg);
  });
  std::vector<int> tets;
  for (std::size_t t = 0; t < below.size(); ++t)
    if (below[t]) tets.push_back(int(t));
  return tets;
}

std::vector<int> tets_below_dihedral(const TetMesh& mesh, double bound_deg, const std::vector<int>& among,
                                     int threads) {
  std::vector<char> below(among.size(), 0);
  parallel_for_chunks(among.size(), 8192, threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) below[i] = below_dihedral(mesh, std::size_t(among[i]), bound_deg);
  });
  std::vector<int> tets;
  for (std::size_t i = 0; i < among.size(); ++i)
    if (below[i]) tets.push_back(among[i]);
  return tets;
}

namespace {

// A summary built one tetrahedron at a time, in order; summary() gives what summarize_quality
// gives for the tetrahedra added so far, bitwise.
class QualityAccumulator {
 public:
  QualityAccumulator() {
    s.joe_liu_histogram.assign(QualitySummary::quality_bins, 0);
    s.radius_ratio_histogram.assign(QualitySummary::quality_bins, 0);
    s.dihedral_histogram.assign(QualitySummary::dihedral_bins, 0);
    s.min_dihedral_deg = 180.0;
    s.min_joe_liu = s.min_radius_ratio = 1.0;
    s.min_volume = INFINITY;
    s.max_volume = -INFINITY;
  }
  void add(const TetQuality& q);
  QualitySummary summary() const;

 private:
  QualitySummary s;  // with the means' sums
};

void QualityAccumulator::add(const TetQuality& q) {
  ++s.tetrahedra;
  const bool positive = q.volume > 0.0;
  s.inverted += q.volume < 0.0;
  s.degenerate += q.volume == 0.0;
  const double joe_liu = positive ? q.joe_liu : 0.0, radius_ratio = positive ? q.radius_ratio : 0.0;
  s.min_dihedral_deg = std::min(s.min_dihedral_deg, q.min_dihedral_deg);
  s.max_dihedral_deg = std::max(s.max_dihedral_deg, q.max_dihedral_deg);
  s.min_joe_liu = std::min(s.min_joe_liu, joe_liu);
  s.mean_joe_liu += joe_liu;
  s.min_radius_ratio = std::min(s.min_radius_ratio, radius_ratio);
  s.mean_radius_ratio += radius_ratio;
  s.max_edge_ratio = std::max(s.max_edge_ratio, q.edge_ratio);
  s.min_volume = std::min(s.min_volume, q.volume);
  s.max_volume = std::max(s.max_volume, q.volume);
  ++s.joe_liu_histogram[std::size_t(histogram_bin(joe_liu, QualitySummary::quality_bins))];
  ++s.radius_ratio_histogram[std::size_t(histogram_bin(radius_ratio, QualitySummary::quality_bins))];
  for (const std::uint8_t bin : q.dihedral_bin) ++s.dihedral_histogram[bin];
}

QualitySummary QualityAccumulator::summary() const {
  if (s.tetrahedra == 0) {
    QualitySummary empty;
    empty.joe_liu_histogram = s.joe_liu_histogram;
    empty.radius_ratio_histogram = s.radius_ratio_histogram;
    empty.dihedral_histogram = s.dihedral_histogram;
    return empty;
  }
  QualitySummary result = s;
  result.mean_joe_liu /= double(s.tetrahedra);
  result.mean_radius_ratio /= double(s.tetrahedra);
  return result;
}

}  // namespace

QualitySummary summarize_quality(const std::vector<TetQuality>& qualities, std::size_t count) {
  QualityAccumulator summary;
  for (std::size_t t = 0; t < std::min(count, qualities.size()); ++t) summary.add(qualities[t]);
  return summary.summary();
}

namespace {

// Calls visit(first, qualities) for the mesh's tetrahedra a chunk at a time, in order, with the
// full qualities of tetrahedra first .. first + qualities.size() - 1, so that at most a chunk's
// records are held at once.
template <typename Visit>
void for_each_quality_chunk(const TetMesh& mesh, int threads, Visit visit) {
  constexpr std::size_t chunk = std::size_t(1) << 18;
  std::vector<TetQuality> qualities;
  for (std::size_t begin = 0; begin < mesh.tets.size(); begin += chunk) {
    const std::size_t end = std::min(mesh.tets.size(), begin + chunk);
    qualities.resize(end - begin);
    parallel_for_chunks(end - begin, 8192, threads, [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) qualities[i] = tet_quality(mesh, mesh.tets[begin + i]);
    });
    visit(begin, qualities);
  }
}

}  // namespace

MeshQualities mesh_qualities(const TetMesh& mesh, std::size_t prefix, int threads) {
  MeshQualities result;
  result.fields.resize(mesh.tets.size());
  QualityAccumulator all;
  for_each_quality_chunk(mesh, threads, [&](std::size_t begin, const std::vector<TetQuality>& qualities) {
    for (std::size_t i = 0; i < qualities.size(); ++i) {
      if (begin + i == prefix) result.prefix = all.summary();
      all.add(qualities[i]);
      const TetQuality& q = qualities[i];
      result.fields[begin + i] = {float(q.min_dihedral_deg), float(q.max_dihedral_deg), float(q.joe_liu),
                                  float(q.radius_ratio)};
    }
  });
  result.all = all.summary();
  if (prefix >= mesh.tets.size()) result.prefix = result.all;
  return result;
}

QualitySummary summarize_mesh_quality(const TetMesh& mesh, int threads) {
  QualityAccumulator all;
  for_each_quality_chunk(mesh, threads, [&](std::size_t, const std::vector<TetQuality>& qualities) {
    for (const TetQuality& q : qualities) all.add(q);
  });
  return all.summary();
}

QualitySummary combine_quality_summaries(const QualitySummary& a, const QualitySummary& b) {
  if (a.tetrahedra == 0) return b;
  if (b.tetrahedra == 0) return a;
  QualitySummary s;
  s.tetrahedra = a.tetrahedra + b.tetrahedra;
  s.inverted = a.inverted + b.inverted;
  s.degenerate = a.degenerate + b.degenerate;
  s.min_dihedral_deg = std::min(a.min_dihedral_deg, b.min_dihedral_deg);
  s.max_dihedral_deg = std::max(a.max_dihedral_deg, b.max_dihedral_deg);
  s.min_joe_liu = std::min(a.min_joe_liu, b.min_joe_liu);
  s.min_radius_ratio = std::min(a.min_radius_ratio, b.min_radius_ratio);
  const double wa = double(a.tetrahedra) / double(s.tetrahedra), wb = double(b.tetrahedra) / double(s.tetrahedra);
  s.mean_joe_liu = wa * a.mean_joe_liu + wb * b.mean_joe_liu;
  s.mean_radius_ratio = wa * a.mean_radius_ratio + wb * b.mean_radius_ratio;
  s.max_edge_ratio = std::max(a.max_edge_ratio, b.max_edge_ratio);
  s.min_volume = std::min(a.min_volume, b.min_volume);
  s.max_volume = std::max(a.max_volume, b.max_volume);
  auto add = [](const std::vector<std::size_t>& x, const std::vector<std::size_t>& y) {
    std::vector<std::size_t> sum = x;
    for (std::size_t i = 0; i < sum.size() && i < y.size(); ++i) sum[i] += y[i];
    return sum;
  };
  s.joe_liu_histogram = add(a.joe_liu_histogram, b.joe_liu_histogram);
  s.radius_ratio_histogram = add(a.radius_ratio_histogram, b.radius_ratio_histogram);
  s.dihedral_histogram = add(a.dihedral_histogram, b.dihedral_histogram);
  return s;
}

}  // namespace molmesh
