#include "mesher/octree/octree_mesher.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <numeric>
#include <stdexcept>
#include <string>

#include "mesher/core/error.hpp"
#include "mesher/core/mesh_ids.hpp"
#include "mesher/core/parallel.hpp"
#include "mesher/core/sort_unique.hpp"
#include "mesher/octree/balanced_octree.hpp"
#include "mesher/tetmesh/radial_extension.hpp"
#include "mesher/surface/level_set_points.hpp"
#include "mesher/tetmesh/tet_improvement.hpp"

namespace molmesh {

namespace {

using Coords = std::array<std::int64_t, 3>;

enum Label : std::uint8_t { outside = 0, solvent = 1, molecule = 2 };

constexpr std::size_t leaves_per_chunk = 4096;
constexpr std::size_t edges_per_chunk = 16384;

// The octree contours the sphere this many outer cells inside S0; one layer of prisms spans the
// gap.
constexpr double inner_sphere_gap = 1.5;

// Lattice points packed 21 bits per axis; leaves marked by the top bit. A tetrahedron's corner is
// either until the vertices are numbered.
using Ref = std::uint64_t;
constexpr Ref leaf_bit = Ref(1) << 63;
Ref point_ref(const Coords& p) { return Ref(p[0]) | Ref(p[1]) << 21 | Ref(p[2]) << 42; }
Coords ref_point(Ref r) { return {std::int64_t(r & 0x1fffff), std::int64_t((r >> 21) & 0x1fffff), std::int64_t((r >> 42) & 0x1fffff)}; }
Ref leaf_ref(int leaf) { return leaf_bit | Ref(leaf); }

// The finest lattice: the sample grid's points, inside the octree's root cube.
struct Lattice {
  Eigen::Vector3d root_lower;  // world position of lattice point (0, 0, 0)
  double h = 1.0;
  Coords grid_offset{};        // lattice coordinates of sample (0, 0, 0)
  const GridSpec* grid = nullptr;                     // the samples'
  const std::vector<std::uint8_t>* inside = nullptr;  // repaired labels of the samples
  Eigen::Vector3d center;
  double radius = 0.0;

  Eigen::Vector3d position(const Coords& p) const {
    return root_lower + h * Eigen::Vector3d(double(p[0]), double(p[1]), double(p[2]));
  }
  Label label(const Coords& p) const {
    const auto& counts = grid->counts;
    std::array<std::size_t, 3> g{};
    bool in_grid = true;
    for (int a = 0; a < 3; ++a) {
      const std::int64_t q = p[a] - grid_offset[a];
      in_grid = in_grid && q >= 0 && q < std::int64_t(counts[a]);
      g[a] = std::size_t(std::max<std::int64_t>(q, 0));
    }
    if (in_grid && (*inside)[grid->index(g[0], g[1], g[2])]) return molecule;
    return (position(p) - center).squaredNorm() < radius * radius ? solvent : outside;
  }
};

// A minimal edge: from `lower` along `axis` for 2^level finest cells, with the leaves around it
// in counter-clockwise order seen from the edge's upper end (consecutive repeats merged).
struct MinimalEdge {
  Coords lower{};
  std::int8_t axis = 0, level = 0, cell_count = 0;
  Label lower_label = outside, upper_label = outside;
  std::array<int, 4> cells{};
  Coords upper() const {
    Coords p = lower;
    p[std::size_t(axis)] += std::int64_t(1) << level;
    return p;
  }
  bool sign_change() const { return lower_label != upper_label; }
};

// The minimal edges a leaf owns: its edges that no finer leaf splits, each owned by the first
// leaf of its level around it.
void leaf_edges(const BalancedOctree& octree, const Lattice& lattice, int leaf_index, std::vector<MinimalEdge>& out) {
  const OctreeCell& leaf = octree.leaves()[std::size_t(leaf_index)];
  const std::int64_t s = leaf.size();
  for (int axis = 0; axis < 3; ++axis) {
    const int b = (axis + 1) % 3, c = (axis + 2) % 3;
    for (int corner = 0; corner < 4; ++corner) {
      MinimalEdge edge;
      edge.axis = std::int8_t(axis);
      edge.level = std::int8_t(leaf.level);
      edge.lower = leaf.lower;
      edge.lower[std::size_t(b)] += (corner & 1) ? s : 0;
      edge.lower[std::size_t(c)] += (corner & 2) ? s : 0;
      edge.lower_label = lattice.label(edge.lower);
      edge.upper_label = lattice.label(edge.upper());
      if (edge.lower_label == outside && edge.upper_label == outside) continue;
      // Quadrants (+b, +c), (-b, +c), (-b, -c), (+b, -c): counter-clockwise about +axis.
      constexpr int signs[4][2] = {{1, 1}, {-1, 1}, {-1, -1}, {1, -1}};
      std::array<int, 4> around{};
      bool minimal = true, owner = false, owner_found = false;
      for (int q = 0; q < 4 && minimal; ++q) {
        Coords probe = edge.lower;
        probe[std::size_t(axis)] += s >> 1;
        if (signs[q][0] < 0) probe[std::size_t(b)] -= 1;
        if (signs[q][1] < 0) probe[std::size_t(c)] -= 1;
        const bool own_quadrant = (signs[q][0] > 0) == ((corner & 1) == 0) && (signs[q][1] > 0) == ((corner & 2) == 0);
        around[std::size_t(q)] = own_quadrant ? leaf_index : octree.leaf_containing(probe, leaf_index);
        if (around[std::size_t(q)] < 0) {
          minimal = false;  // on the root's boundary, beyond S0
          break;
        }
        const int level = octree.leaves()[std::size_t(around[std::size_t(q)])].level;
        if (level < leaf.level) minimal = false;
        if (level == leaf.level && !owner_found) {
          owner_found = true;
          owner = around[std::size_t(q)] == leaf_index;
        }
      }
      if (!minimal || !owner) continue;
      int count = 0;
      for (int q = 0; q < 4; ++q)
        if (count == 0 || edge.cells[std::size_t(count - 1)] != around[std::size_t(q)]) edge.cells[std::size_t(count++)] = around[std::size_t(q)];
      if (count > 1 && edge.cells[std::size_t(count - 1)] == edge.cells[0]) --count;
      edge.cell_count = std::int8_t(count);
      out.push_back(edge);
    }
  }
}

std::vector<MinimalEdge> minimal_edges(const BalancedOctree& octree, const Lattice& lattice, int threads) {
  const std::size_t n = octree.leaves().size();
  const std::size_t chunks = (n + leaves_per_chunk - 1) / leaves_per_chunk;
  std::vector<std::vector<MinimalEdge>> parts(chunks);
  parallel_for_chunks(n, leaves_per_chunk, threads, [&](std::size_t begin, std::size_t end) {
    auto& part = parts[begin / leaves_per_chunk];
    for (std::size_t l = begin; l < end; ++l) leaf_edges(octree, lattice, int(l), part);
  });
  std::size_t total = 0;
  for (const auto& part : parts) total += part.size();
  std::vector<MinimalEdge> edges;
  edges.reserve(total);
  for (auto& part : parts) {
    edges.insert(edges.end(), part.begin(), part.end());
    part = {};
  }
  return edges;
}

// The octree's root: the smallest cube of 2^n lattice cells, n > outer_level, from a lattice point
// below both the sample grid and S0's bounding box, holding both.
struct Root {
  Eigen::Vector3d lower;
  int level = 0;
};

Root octree_root(const GridSpec& grid, const Eigen::Vector3d& center, double radius, double outer_cell,
                 int outer_level) {
  const double h = grid.spacing;
  const Eigen::Vector3d grid_upper =
      grid.point(grid.counts[0] - 1, grid.counts[1] - 1, grid.counts[2] - 1);
  const Eigen::Vector3d margin = Eigen::Vector3d::Constant(radius + outer_cell);
  const Eigen::Vector3d lower = grid.origin.cwiseMin(center - margin), upper = grid_upper.cwiseMax(center + margin);
  Root root;
  // Multiples of h from the grid's origin, so that the samples are lattice points.
  for (int a = 0; a < 3; ++a) root.lower[a] = grid.origin[a] - h * std::ceil((grid.origin[a] - lower[a]) / h - 1e-9);
  const double extent = (upper - root.lower).maxCoeff() / h;
  root.level = std::max(outer_level + 2, int(std::ceil(std::log2(extent + 1.0))));
  if (root.level > max_octree_root_level)
    throw InputError("the octree would need 2^" + std::to_string(root.level) +
                     " cells per axis to hold the outer sphere at this spacing; use a smaller outer sphere or a "
                     "coarser spacing");
  return root;
}

std::vector<BalancedOctree::Seed> octree_seeds(const Lattice& lattice, const OctreeMeshOptions& options,
                                               int outer_level, int root_level) {
  std::vector<BalancedOctree::Seed> seeds;
  // Cells with a molecular sign change at the finest level: then every leaf around a molecular
  // sign-change edge is a finest cell (it holds a finest cell with that edge).
  const GridSpec& spec = *lattice.grid;
  const auto& inside = *lattice.inside;
  const std::size_t nx = spec.counts[0], ny = spec.counts[1], nz = spec.counts[2];
  for (std::size_t i = 0; i + 1 < nx; ++i)
    for (std::size_t j = 0; j + 1 < ny; ++j)
      for (std::size_t k = 0; k + 1 < nz; ++k) {
        int count = 0;
        for (int c = 0; c < 8; ++c) count += inside[spec.index(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1))];
        if (count > 0 && count < 8)
          seeds.push_back({0, {std::int64_t(i) + lattice.grid_offset[0], std::int64_t(j) + lattice.grid_offset[1],
                               std::int64_t(k) + lattice.grid_offset[2]}});
      }
  // Refinement regions: finest cells whose centre lies in the ball.
  const std::int64_t extent = std::int64_t(1) << root_level;
  for (const auto& region : options.refinement_regions) {
    Coords lo{}, hi{};
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::max<std::int64_t>(0, std::int64_t(std::floor((region.center[a] - region.radius - lattice.root_lower[a]) / lattice.h)));
      hi[a] = std::min<std::int64_t>(extent - 1, std::int64_t(std::ceil((region.center[a] + region.radius - lattice.root_lower[a]) / lattice.h)));
    }
    for (std::int64_t x = lo[0]; x <= hi[0]; ++x)
      for (std::int64_t y = lo[1]; y <= hi[1]; ++y)
        for (std::int64_t z = lo[2]; z <= hi[2]; ++z) {
          const Eigen::Vector3d middle = lattice.position({x, y, z}) + Eigen::Vector3d::Constant(0.5 * lattice.h);
          if ((middle - region.center).norm() <= region.radius) seeds.push_back({0, {x, y, z}});
        }
  }
  // Cells of the outer level that cut the inner sphere.
  const double edge = lattice.h * double(std::int64_t(1) << outer_level);
  const std::int64_t cells = extent >> outer_level;
  Coords lo{}, hi{};
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::max<std::int64_t>(0, std::int64_t(std::floor((lattice.center[a] - lattice.radius - lattice.root_lower[a]) / edge)) - 1);
    hi[a] = std::min<std::int64_t>(cells - 1, std::int64_t(std::floor((lattice.center[a] + lattice.radius - lattice.root_lower[a]) / edge)) + 1);
  }
  for (std::int64_t x = lo[0]; x <= hi[0]; ++x)
    for (std::int64_t y = lo[1]; y <= hi[1]; ++y)
      for (std::int64_t z = lo[2]; z <= hi[2]; ++z) {
        const Eigen::Vector3d low = lattice.root_lower + edge * Eigen::Vector3d(double(x), double(y), double(z));
        const Eigen::Vector3d high = low + Eigen::Vector3d::Constant(edge);
        const Eigen::Vector3d nearest = lattice.center.cwiseMax(low).cwiseMin(high);
        double farthest = 0.0;
        for (int a = 0; a < 3; ++a) {
          const double d = std::max(std::abs(low[a] - lattice.center[a]), std::abs(high[a] - lattice.center[a]));
          farthest += d * d;
        }
        if ((nearest - lattice.center).norm() <= lattice.radius && std::sqrt(farthest) >= lattice.radius)
          seeds.push_back({outer_level, {x, y, z}});
      }
  return seeds;
}

// The crossing of the sphere on the edge from `in` (inside it) to `out`, with the outward normal.
Crossing sphere_crossing(const Eigen::Vector3d& in, const Eigen::Vector3d& out, const Eigen::Vector3d& center,
                         double radius) {
  const Eigen::Vector3d d = out - in, f = in - center;
  const double a = d.squaredNorm(), b = 2.0 * f.dot(d), c = f.squaredNorm() - radius * radius;
  const double t = std::clamp((-b + std::sqrt(std::max(0.0, b * b - 4.0 * a * c))) / (2.0 * a), 0.0, 1.0);
  Crossing crossing;
  crossing.point = in + t * d;
  crossing.normal = (crossing.point - center).normalized();
  return crossing;
}

enum class CellKind : std::uint8_t { interior, molecular, sphere };

// Kinds of the leaves and, for boundary leaves, their targets (projected minimisers).
struct BoundaryCells {
  std::vector<CellKind> kind;
  std::vector<Eigen::Vector3d> target;  // per leaf (unused for interior ones)
  std::size_t molecular_edges = 0, sphere_edges = 0;
  std::vector<std::size_t> crossing_edges;  // the sign-change edges, ascending
  std::vector<Crossing> crossings;          // on each of them
};

BoundaryCells boundary_cells(const ImplicitModel& model, const BalancedOctree& octree, const Lattice& lattice,
                             const std::vector<MinimalEdge>& edges, const OctreeMeshOptions& options) {
  const std::size_t leaves = octree.leaves().size();
  BoundaryCells result;
  result.kind.assign(leaves, CellKind::interior);
  result.target.assign(leaves, Eigen::Vector3d::Zero());
  std::vector<std::size_t>& changing = result.crossing_edges;
  for (std::size_t e = 0; e < edges.size(); ++e)
    if (edges[e].sign_change()) changing.push_back(e);
  std::vector<Crossing>& crossings = result.crossings;
  crossings.resize(changing.size());
  std::vector<char> failure(changing.size(), 0);
  parallel_for_chunks(changing.size(), 1024, options.threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      const MinimalEdge& edge = edges[changing[i]];
      const Eigen::Vector3d lower = lattice.position(edge.lower), upper = lattice.position(edge.upper());
      const bool lower_first = edge.lower_label > edge.upper_label;  // the end nearer the molecule
      const Eigen::Vector3d& in = lower_first ? lower : upper;
      const Eigen::Vector3d& out = lower_first ? upper : lower;
      const Label high = std::max(edge.lower_label, edge.upper_label), low = std::min(edge.lower_label, edge.upper_label);
      if (high == molecule && low == solvent) crossings[i] = edge_crossing(model, in, out);
      else if (high == solvent && low == outside)
        crossings[i] = sphere_crossing(in, out, lattice.center, lattice.radius);
      else failure[i] = 1;
    }
  });
  if (std::find(failure.begin(), failure.end(), 1) != failure.end())
    throw InputError("the outer sphere S0 (radius " + std::to_string(options.outer_radius) +
                     " Å, contoured 1.5 outer cells inside) cuts the molecule; use a larger outer radius or smaller "
                     "outer cells");

  // Crossings by leaf, in edge order.
  std::vector<std::size_t> offsets(leaves + 1, 0);
  for (const std::size_t e : changing)
    for (int c = 0; c < edges[e].cell_count; ++c) ++offsets[std::size_t(edges[e].cells[std::size_t(c)]) + 1];
  for (std::size_t l = 0; l < leaves; ++l) offsets[l + 1] += offsets[l];
  std::vector<std::size_t> by_leaf(offsets.back()), fill(offsets.begin(), offsets.end() - 1);
  for (std::size_t i = 0; i < changing.size(); ++i) {
    const MinimalEdge& edge = edges[changing[i]];
    const CellKind kind = std::max(edge.lower_label, edge.upper_label) == molecule ? CellKind::molecular : CellKind::sphere;
    (kind == CellKind::molecular ? result.molecular_edges : result.sphere_edges)++;
    for (int c = 0; c < edge.cell_count; ++c) {
      const std::size_t leaf = std::size_t(edge.cells[std::size_t(c)]);
      if (result.kind[leaf] != CellKind::interior && result.kind[leaf] != kind)
        throw InputError("the outer sphere S0 (radius " + std::to_string(options.outer_radius) +
                         " Å, contoured 1.5 outer cells inside) passes through cells the molecular surface "
                         "crosses; use a larger outer radius or smaller outer cells");
      result.kind[leaf] = kind;
      by_leaf[fill[leaf]++] = i;
    }
  }
  parallel_for_chunks(leaves, leaves_per_chunk, options.threads, [&](std::size_t begin, std::size_t end) {
    std::vector<Crossing> own;
    for (std::size_t l = begin; l < end; ++l) {
      if (result.kind[l] == CellKind::interior) continue;
      own.clear();
      for (std::size_t k = offsets[l]; k < offsets[l + 1]; ++k) own.push_back(crossings[by_leaf[k]]);
      const OctreeCell& leaf = octree.leaves()[l];
      const double edge = lattice.h * double(leaf.size());
      const Eigen::Vector3d x = qef_minimiser(own, lattice.position(leaf.lower), edge, options.singular_value_cutoff);
      result.target[l] = result.kind[l] == CellKind::molecular
                             ? project_onto_level_set(model, x, edge)
                             : x;
    }
  });
  return result;
}

// Tetrahedra and tagged faces with corners as references (lattice points or leaves).
struct RawMesh {
  std::vector<std::array<Ref, 4>> tets;
  std::vector<int> regions;
  std::vector<std::array<Ref, 3>> faces;
  std::vector<int> face_ids;
};

int region_of(Label label) { return label == molecule ? mesh_ids::molecule : mesh_ids::solvent; }

void edge_tetrahedra(const MinimalEdge& edge, const BoundaryCells& boundary, bool mesh_interior, RawMesh& out) {
  const Ref a = point_ref(edge.lower), b = point_ref(edge.upper());
  const int k = edge.cell_count;
  auto m = [&](int i) { return leaf_ref(edge.cells[std::size_t(i % k)]); };
  auto keep = [&](Label label) { return label != outside && (mesh_interior || label != molecule); };
  if (!edge.sign_change()) {
    if (!keep(edge.lower_label)) return;
    for (int i = 0; i < k; ++i) {
      out.tets.push_back({a, b, m(i), m(i + 1)});
      out.regions.push_back(region_of(edge.lower_label));
    }
    return;
  }
  // The polygon's triangles, counter-clockwise about the edge's direction.
  std::array<std::array<Ref, 3>, 2> triangles{};
  int count = 1;
  if (k == 3) {
    triangles[0] = {m(0), m(1), m(2)};
  } else {
    count = 2;
    const auto& t = boundary.target;
    const auto p = [&](int i) -> const Eigen::Vector3d& { return t[std::size_t(edge.cells[std::size_t(i)])]; };
    if (quad_cut_along_02(p(0), p(1), p(2), p(3))) triangles = {{{m(0), m(1), m(2)}, {m(0), m(2), m(3)}}};
    else triangles = {{{m(0), m(1), m(3)}, {m(1), m(2), m(3)}}};
  }
  const bool molecular = std::max(edge.lower_label, edge.upper_label) == molecule;
  // The face's normal points to the end of lower label (the solvent from the molecule, outside
  // from the solvent): along the edge when that is the upper end.
  const bool normal_along_edge = edge.upper_label < edge.lower_label;
  for (int t = 0; t < count; ++t) {
    const auto& tri = triangles[std::size_t(t)];
    if (keep(edge.lower_label)) {
      out.tets.push_back({a, tri[0], tri[1], tri[2]});
      out.regions.push_back(region_of(edge.lower_label));
    }
    if (keep(edge.upper_label)) {
      out.tets.push_back({b, tri[0], tri[2], tri[1]});
      out.regions.push_back(region_of(edge.upper_label));
    }
    out.faces.push_back(normal_along_edge ? tri : std::array<Ref, 3>{tri[0], tri[2], tri[1]});
    out.face_ids.push_back(molecular ? mesh_ids::molecular_surface : mesh_ids::outer_boundary);
  }
}

// The tetrahedra and tagged faces of the minimal edges in chunk `chunk` (edges_per_chunk of them).
RawMesh chunk_tetrahedra(const std::vector<MinimalEdge>& edges, std::size_t chunk, const BoundaryCells& boundary,
                         bool mesh_interior) {
  RawMesh raw;
  const std::size_t end = std::min(edges.size(), (chunk + 1) * edges_per_chunk);
  for (std::size_t e = chunk * edges_per_chunk; e < end; ++e) edge_tetrahedra(edges[e], boundary, mesh_interior, raw);
  return raw;
}

// What the numbering of the vertices needs from the extraction's tetrahedra, gathered without
// holding them: the lattice points among their corners (sorted, each once), the leaves among
// them, and where each chunk's tetrahedra and faces start in the mesh.
struct ExtractedCorners {
  std::vector<Ref> points;
  std::vector<char> leaf_used;
  std::vector<std::size_t> tet_start, face_start;  // per chunk, and the totals last
};

// The first of the extraction's two passes over the edges, a chunk at a time on `threads`: each
// chunk's tetrahedra are made, their corners kept, and the tetrahedra dropped, so that at most a
// chunk per thread is held beside the corners (4jsv: 212 MB of tetrahedra as references). Each
// chunk sorts its own corners first: neighbouring tetrahedra share most of them, so what is left
// to sort together is a fraction of the corners.
ExtractedCorners extracted_corners(const std::vector<MinimalEdge>& edges, const BoundaryCells& boundary,
                                   bool mesh_interior, std::size_t leaves, int threads) {
  const std::size_t chunks = (edges.size() + edges_per_chunk - 1) / edges_per_chunk;
  std::vector<std::vector<Ref>> points(chunks), leaf_refs(chunks);
  ExtractedCorners corners;
  corners.tet_start.assign(chunks + 1, 0);
  corners.face_start.assign(chunks + 1, 0);
  parallel_for_chunks(chunks, 1, threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t c = begin; c < end; ++c) {
      const RawMesh raw = chunk_tetrahedra(edges, c, boundary, mesh_interior);
      for (const auto& tet : raw.tets)
        for (const Ref r : tet) (r & leaf_bit ? leaf_refs[c] : points[c]).push_back(r);
      sort_unique(points[c]);
      sort_unique(leaf_refs[c]);
      corners.tet_start[c + 1] = raw.tets.size();
      corners.face_start[c + 1] = raw.faces.size();
    }
  });
  std::partial_sum(corners.tet_start.begin(), corners.tet_start.end(), corners.tet_start.begin());
  std::partial_sum(corners.face_start.begin(), corners.face_start.end(), corners.face_start.begin());
  corners.leaf_used.assign(leaves, 0);
  for (std::size_t c = 0; c < chunks; ++c) {
    corners.points.insert(corners.points.end(), points[c].begin(), points[c].end());
    points[c] = {};
    for (const Ref r : leaf_refs[c]) corners.leaf_used[std::size_t(r & ~leaf_bit)] = 1;
    leaf_refs[c] = {};
  }
  parallel_sort(corners.points, threads);
  corners.points.erase(std::unique(corners.points.begin(), corners.points.end()), corners.points.end());
  return corners;
}

// Numbers the vertices (molecular-surface cells, inner-sphere cells, lattice points, interior
// cells, each in Morton order) and places them at their start positions in result.mesh;
// leaf_id and point_ids (sorted by reference) give each corner reference its vertex.
void number_vertices(const ExtractedCorners& corners, const BalancedOctree& octree, const Lattice& lattice,
                     const BoundaryCells& boundary, OctreePrimalMesh& result, std::vector<int>& leaf_id,
                     std::vector<std::pair<Ref, int>>& point_ids, int threads) {
  const std::size_t leaves = octree.leaves().size();
  // Morton order of the lattice points, for locality.
  std::vector<std::pair<std::uint64_t, Ref>> ordered;
  ordered.reserve(corners.points.size());
  for (const Ref r : corners.points) ordered.emplace_back(morton_code(ref_point(r)), r);
  parallel_sort(ordered, threads);
  leaf_id.assign(leaves, -1);
  auto centre = [&](std::size_t l) {
    const OctreeCell& leaf = octree.leaves()[l];
    return Eigen::Vector3d(lattice.position(leaf.lower) + Eigen::Vector3d::Constant(0.5 * lattice.h * double(leaf.size())));
  };
  TetMesh& mesh = result.mesh;
  for (const CellKind kind : {CellKind::molecular, CellKind::sphere})
    for (std::size_t l = 0; l < leaves; ++l)
      if (corners.leaf_used[l] && boundary.kind[l] == kind) {
        leaf_id[l] = int(mesh.vertices.size());
        mesh.vertices.push_back(centre(l));
        if (kind == CellKind::molecular) {
          result.molecular_surface.vertices.push_back(boundary.target[l]);
          ++result.surface_vertices;
        } else {
          result.sphere_targets.push_back(boundary.target[l]);
          ++result.sphere_vertices;
        }
      }
  point_ids.clear();
  point_ids.reserve(ordered.size());
  for (const auto& [code, r] : ordered) {
    point_ids.emplace_back(r, int(mesh.vertices.size()));
    mesh.vertices.push_back(lattice.position(ref_point(r)));
  }
  std::sort(point_ids.begin(), point_ids.end());
  for (std::size_t l = 0; l < leaves; ++l)
    if (corners.leaf_used[l] && boundary.kind[l] == CellKind::interior) {
      leaf_id[l] = int(mesh.vertices.size());
      mesh.vertices.push_back(centre(l));
    }
}

// The second pass: each chunk's tetrahedra and tagged faces are made again and written, on the
// numbered vertices, where extracted_corners placed them, so the mesh is the one a single pass
// would give whatever the thread count.
void add_extracted_elements(const std::vector<MinimalEdge>& edges, const BoundaryCells& boundary, bool mesh_interior,
                            const ExtractedCorners& corners, const std::vector<int>& leaf_id,
                            const std::vector<std::pair<Ref, int>>& point_ids, OctreePrimalMesh& result, int threads) {
  auto id = [&](Ref r) {
    if (r & leaf_bit) return leaf_id[std::size_t(r & ~leaf_bit)];
    const auto it = std::lower_bound(point_ids.begin(), point_ids.end(), std::make_pair(r, -1));
    return it->second;
  };
  TetMesh& mesh = result.mesh;
  mesh.tets.resize(corners.tet_start.back());
  mesh.tet_regions.resize(corners.tet_start.back());
  mesh.boundary_faces.resize(corners.face_start.back());
  mesh.boundary_ids.resize(corners.face_start.back());
  const std::size_t chunks = corners.tet_start.size() - 1;
  parallel_for_chunks(chunks, 1, threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t c = begin; c < end; ++c) {
      const RawMesh raw = chunk_tetrahedra(edges, c, boundary, mesh_interior);
      for (std::size_t t = 0, to = corners.tet_start[c]; t < raw.tets.size(); ++t, ++to) {
        const auto& tet = raw.tets[t];
        mesh.tets[to] = {id(tet[0]), id(tet[1]), id(tet[2]), id(tet[3])};
        mesh.tet_regions[to] = raw.regions[t];
      }
      for (std::size_t f = 0, to = corners.face_start[c]; f < raw.faces.size(); ++f, ++to) {
        mesh.boundary_faces[to] = {id(raw.faces[f][0]), id(raw.faces[f][1]), id(raw.faces[f][2])};
        mesh.boundary_ids[to] = raw.face_ids[f];
      }
    }
  });
  for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f)
    if (mesh.boundary_ids[f] == mesh_ids::molecular_surface) result.molecular_surface.triangles.push_back(mesh.boundary_faces[f]);
}

// Where the molecular surface passes within `clearance` edge lengths of a lattice point, the
// point's pyramids over that surface are flat. Such points get a target that far from the crossing's tangent
// plane, on their own side: per point, from the crossing nearest to it.
std::vector<Eigen::Vector3d> lattice_point_targets(const TetMesh& mesh, const std::vector<MinimalEdge>& edges,
                                                   const BoundaryCells& boundary,
                                                   const std::vector<std::pair<Ref, int>>& point_ids,
                                                   std::size_t lattice_begin, const Lattice& lattice,
                                                   double clearance) {
  const std::size_t count = point_ids.size();
  std::vector<Eigen::Vector3d> targets(mesh.vertices.begin() + std::ptrdiff_t(lattice_begin),
                                       mesh.vertices.begin() + std::ptrdiff_t(lattice_begin + count));
  std::vector<double> nearest(count, std::numeric_limits<double>::infinity());
  for (std::size_t i = 0; i < boundary.crossing_edges.size(); ++i) {
    const MinimalEdge& edge = edges[boundary.crossing_edges[i]];
    if (std::max(edge.lower_label, edge.upper_label) != molecule) continue;
    const Crossing& crossing = boundary.crossings[i];
    const double length = lattice.h * double(std::int64_t(1) << edge.level);
    for (const bool lower_end : {true, false}) {
      const Label label = lower_end ? edge.lower_label : edge.upper_label;
      const Label other = lower_end ? edge.upper_label : edge.lower_label;
      if (label == outside) continue;
      const Ref ref = point_ref(lower_end ? edge.lower : edge.upper());
      const auto it = std::lower_bound(point_ids.begin(), point_ids.end(), std::make_pair(ref, -1));
      if (it == point_ids.end() || it->first != ref) continue;  // a point of no tetrahedron
      const std::size_t k = std::size_t(it->second) - lattice_begin;
      const Eigen::Vector3d p = lattice.position(lower_end ? edge.lower : edge.upper());
      const double distance = std::abs(crossing.normal.dot(p - crossing.point));
      if (distance >= clearance * length || distance >= nearest[k]) continue;
      nearest[k] = distance;
      // The normal points from the higher label to the lower (molecule to solvent, solvent out).
      const double side = label > other ? -1.0 : 1.0;
      targets[k] = p + side * (clearance * length - distance) * crossing.normal;
    }
  }
  return targets;
}

}  // namespace

int octree_outer_level(double h, double outer_cell) {
  return std::max(0, int(std::floor(std::log2(outer_cell / h) + 1e-9)));
}

OctreePrimalMesh octree_primal_mesh(const ImplicitModel& model, const NarrowBandGrid& samples,
                                    const OctreeMeshOptions& options) {
  if (!(options.outer_radius > 0.0)) throw InputError("the outer sphere's radius must be positive");
  if (options.grading < 1) throw InputError("the octree's grading must be at least 1 cell per size");
  ManifoldLabelReport label_report;
  const std::vector<std::uint8_t> inside =
      manifold_inside_labels(samples, model, options.labels, &label_report);
  if (label_report.inside_points == 0)
    throw InputError("no sample lies inside the molecule at this spacing; use a finer spacing");

  const double h = samples.spec.spacing;
  const double outer_cell = options.outer_cell > 0.0 ? options.outer_cell : 0.2 * options.outer_radius;
  const int outer_level = octree_outer_level(h, outer_cell);
  const Root root = octree_root(samples.spec, options.center, options.outer_radius, h * double(1 << outer_level),
                                outer_level);
  Lattice lattice;
  lattice.root_lower = root.lower;
  lattice.h = h;
  for (int a = 0; a < 3; ++a) lattice.grid_offset[a] = std::llround((samples.spec.origin[a] - root.lower[a]) / h);
  lattice.grid = &samples.spec;
  lattice.inside = &inside;
  lattice.center = options.center;
  lattice.radius = options.outer_radius - inner_sphere_gap * h * double(1 << outer_level);
  if (!(lattice.radius > 0.0))
    throw InputError("the outer cells (" + std::to_string(h * double(1 << outer_level)) +
                     " Å) are too large for the outer sphere's radius " + std::to_string(options.outer_radius) +
                     " Å; use smaller outer cells");

  const BalancedOctree octree(root.level, octree_seeds(lattice, options, outer_level, root.level), options.grading);
  const std::vector<MinimalEdge> edges = minimal_edges(octree, lattice, options.threads);
  const BoundaryCells boundary = boundary_cells(model, octree, lattice, edges, options);
  // Two passes over the edges' tetrahedra, so that they are never all held as references.
  OctreePrimalMesh result;
  std::vector<std::pair<Ref, int>> point_ids;
  {
    const ExtractedCorners corners =
        extracted_corners(edges, boundary, options.mesh_interior, octree.leaves().size(), options.threads);
    std::vector<int> leaf_id;
    number_vertices(corners, octree, lattice, boundary, result, leaf_id, point_ids, options.threads);
    add_extracted_elements(edges, boundary, options.mesh_interior, corners, leaf_id, point_ids, result, options.threads);
  }
  const std::size_t lattice_begin = result.surface_vertices + result.sphere_vertices;
  OctreeMeshReport& placed = result.report;
  VertexPlacementOptions placement;
  placement.threads = options.threads;
  VertexPlacementOptions sphere_placement = placement;
  sphere_placement.quality_floor = 0.1;
  placed.cleared_lattice = place_vertices(
      result.mesh, lattice_begin,
      lattice_point_targets(result.mesh, edges, boundary, point_ids, lattice_begin, lattice, options.surface_clearance),
      placement);
  // The inner sphere's vertices need not lie on it, so they go as near their minimisers as good
  // tetrahedra allow; then one layer of prisms reaches S0 itself.
  placed.sphere_placement = place_vertices(result.mesh, result.surface_vertices, result.sphere_targets, sphere_placement);
  RadialExtensionOptions to_sphere;
  to_sphere.outer_radius = options.outer_radius;
  to_sphere.layers = 1;
  to_sphere.center = options.center;
  to_sphere.sphere_tolerance = 1.0;
  const std::size_t before_layer = result.mesh.vertices.size();
  placed.sphere_layer = extend_radially(result.mesh, to_sphere);
  // S0's triangles are the inner sphere's, projected; smoothing them on S0 evens out the
  // triangles a later extension to S1 builds its prisms on.
  placed.sphere_smoothing_moves = smooth_sphere_vertices(result.mesh, before_layer, result.mesh.vertices.size() - before_layer,
                                                         options.center, options.outer_radius, 0.3, 20, options.threads);

  OctreeMeshReport& report = result.report;
  report.root_level = root.level;
  report.finest_edge = h;
  report.outer_edge = h * double(1 << outer_level);
  std::map<int, std::size_t> by_level;
  for (const auto& leaf : octree.leaves()) ++by_level[leaf.level];
  for (const auto& [level, count] : by_level) report.leaves_by_edge.emplace_back(h * double(1 << level), count);
  report.labels = label_report;
  report.minimal_edges = edges.size();
  report.molecular_sign_changes = boundary.molecular_edges;
  report.sphere_sign_changes = boundary.sphere_edges;
  return result;
}

}  // namespace molmesh
