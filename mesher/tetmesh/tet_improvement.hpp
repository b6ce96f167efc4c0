#pragma once
// Quality improvement of a tetrahedral mesh (paper section 5): interior vertices relocated to
// the mass centre of their star (eq. 23), then edge contraction of the worst tetrahedra, then
// flips of the bad tetrahedra left. No
// boundary or interface vertex moves, so the molecular surface, the outer boundary and every
// region's volume stay as they are.
//
// Rules.
// - Free vertices: those on no tagged face, no face of a single tetrahedron and no face between
//   two regions. A free vertex's star lies in one region (adjacent tetrahedra around it share a
//   face through it, which would otherwise be an interface).
// - Star quality: the worst Joe-Liu parameter and the smallest dihedral angle over the star's
//   tetrahedra. A change is accepted only if every tetrahedron it touches keeps a positive
//   volume and neither of the two worst values gets worse; so the mesh's minimum Joe-Liu and
//   minimum dihedral angle never decrease, and no tetrahedron is ever inverted.
// - Relocation (eq. 23): m(p_i) = p_i / 4 + (1 / (4 V_i)) sum_j V_ij p_j, with V_ij the volume of
//   the tetrahedra around edge p_i p_j and V_i that of the star. This is the volume-weighted mean
//   of the star's tetrahedron centroids, the minimiser of eq. 21 over the star for fixed
//   volumes. If the full move is refused, 1/2, 1/4 and 1/8 of it are tried. Vertices are
//   visited in index order (Gauss-Seidel, serial), so the result does not depend on threads.
// - Contraction: the tetrahedra in the worst `contract_fraction` by Joe-Liu or by minimum
//   dihedral angle (and any below the absolute bounds), worst Joe-Liu first. For each, every edge
//   with two free endpoints a, b is tried, contracted to its midpoint, to a or to b; and (with
//   contract_to_fixed) every edge from a free vertex b to a fixed vertex a not on the domain's
//   hull (a molecular-surface vertex, say; the outer boundary is the hull), contracted to a, so
//   b vanishes into a vertex that does not move. A candidate must satisfy the link condition
//   Lk(a) n Lk(b) = Lk(ab) (the mesh stays a manifold of the same topology), the acceptance rule
//   above over the tetrahedra that change (b's star, and a's when a moves), and improve at least
//   one of their two worst values strictly; the best one (largest worst Joe-Liu) is applied.
//   The tetrahedra around the edge disappear and b is replaced by a elsewhere.
// - Flips: every tetrahedron below flip_below_dihedral_deg or flip_below_joe_liu, worst dihedral
//   first, tries the 2-3 flips across its faces and the 3-2 flips of its edges. A flip never
//   crosses a region interface or the boundary (both tetrahedra of a 2-3 flip, all three of a
//   3-2 flip in one region, the 3-2 ring closed), so tagged faces stay; it must make the worst
//   of the tetrahedra it replaces strictly better by the acceptance rule, and the best such flip
//   is applied. Where no flip helps, each interior edge of the tetrahedron (one region all
//   around, no tagged face through it) is tried for a split: the tetrahedra around it become
//   two each, joined at a new free vertex, which moves to the mass centre of its new star (eq.
//   23); accepted by the same rule. Passes repeat until one applies nothing (at most 8). These
//   reach what moves and contractions cannot: slivers between fixed vertices, such as a
//   tetrahedron on two almost coplanar triangles of the molecular surface.
// - Optimisation (optimize_below_dihedral_deg > 0): each free corner of a tetrahedron below that
//   angle, worst first, is moved by a pattern search (axis and diagonal steps, and steps towards
//   the point that would make its star's worst tetrahedron regular, halving from a quarter of
//   its mean edge) while the acceptance rule calls the move better; up to three passes. Eq. 23
//   balances a star and leaves a sliver whose mass centre is no better; this targets the sliver.
// - Then `final_sweeps` more relocation sweeps, and the mesh is compacted: removed tetrahedra
//   and unused vertices dropped, the others kept in order (so boundary vertices keep their
//   indices when they come before every removed vertex, as in TetGen's output).
// - Limits. Boundary triangles never change, so a tetrahedron with three faces on the boundary,
//   or with two on almost coplanar boundary triangles whose sixth edge cannot be split (it lies
//   on the boundary too), stays as it is: on coarse meshes such elements hold the minimum.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "mesher/tetmesh/tet_mesh.hpp"
#include "mesher/tetmesh/tet_quality.hpp"

namespace molmesh {

struct TetImprovementOptions {
  int smoothing_sweeps = 3;          // relocation sweeps before contraction
  double contract_fraction = 0.01;   // worst share of tetrahedra whose edges are tried (0: none)
  double contract_below_joe_liu = 0.0;       // also every tetrahedron below this Joe-Liu value
  double contract_below_dihedral_deg = 0.0;  // and below this minimum dihedral angle
  bool contract_to_fixed = true;     // also contract a free vertex onto a fixed neighbour
  double flip_below_dihedral_deg = 20.0;  // 2-3 and 3-2 flips for tetrahedra below this angle
  double flip_below_joe_liu = 0.25;       // or below this Joe-Liu value (both 0: no flips)
  int final_sweeps = 1;              // relocation sweeps after contraction
  double optimize_below_dihedral_deg = 15.0;  // pattern search for corners of worse tetrahedra (0: none)
  // A free vertex whose star's smallest dihedral angle is at least this is left where it is by
  // the relocation sweeps (180: every free vertex is relocated). Meshes that are mostly regular
  // already, such as the octree's, save most of the sweeps' time this way.
  double settled_min_dihedral_deg = 180.0;
  // The report's quality summaries of the mesh before and after, a pass over it each; a caller
  // that summarises the mesh itself turns them off, and they stay empty.
  bool summarize_before = true, summarize_after = true;
  int threads = 0;                   // for the quality summaries only (0: all)
};

struct TetImprovementReport {
  QualitySummary before, after;
  std::size_t free_vertices = 0;         // vertices allowed to move (before contraction)
  std::size_t moves = 0;                 // accepted relocations, all sweeps
  std::size_t refused_moves = 0;         // relocations refused at every step length
  std::size_t optimized_moves = 0;       // vertices the optimisation moved
  std::size_t contraction_candidates = 0;  // worst tetrahedra whose edges were tried
  std::size_t contractions = 0;          // edges contracted
  std::size_t contractions_onto_fixed = 0;  // of which a free vertex into a fixed one
  std::size_t removed_vertices = 0, removed_tetrahedra = 0;  // by contractions
  std::size_t flips_23 = 0, flips_32 = 0;  // flips applied
  std::size_t edge_splits = 0;              // interior edges split (one vertex added each)
  std::size_t replaced_tetrahedra = 0, replacing_tetrahedra = 0;  // by flips and splits
  // Wall-clock seconds: adjacency and compaction, relocation sweeps, contraction, flips, the two
  // quality summaries.
  double setup_seconds = 0.0, smoothing_seconds = 0.0, contraction_seconds = 0.0, flip_seconds = 0.0,
         summary_seconds = 0.0;
};

// Vertices that must not move: on a tagged face, a face of one tetrahedron, or a face between
// regions.
std::vector<bool> fixed_vertices(const TetMesh& mesh, int threads = 0);

// fixed_vertices one vertex at a time, each worked out when first asked: for a caller that looks
// at a few vertices of a large mesh. `mesh` (its tetrahedra and tags) and `around` (its stars)
// must outlive the test and not change. Threads may ask at once: an answer depends on the mesh
// only, so two threads working out the same vertex store the same state.
class FixedVertexTest {
 public:
  FixedVertexTest(const TetMesh& mesh, const VertexTets& around);
  bool operator()(std::size_t v) const;

 private:
  static constexpr char unknown_state = 0, free_state = 1, fixed_state = 2;
  const TetMesh& mesh_;
  const VertexTets& around_;
  std::unique_ptr<std::atomic<char>[]> state_;
};

// Eq. 23 for vertex v of `mesh` with star `star` (indices of the tetrahedra using v).
Eigen::Vector3d star_mass_center(const TetMesh& mesh, int v, const std::vector<int>& star);

// The whole improvement as described above. Throws InputError for a mesh that has inverted or
// degenerate tetrahedra (nothing could keep them from getting worse) or negative options.
TetImprovementReport improve_tet_mesh(TetMesh& mesh, const TetImprovementOptions& options = {});

// improve_tet_mesh on the tetrahedra within `rings` vertex rings of the `seeds` only (rings 1:
// the seeds' stars): they are cut out, improved and put back, so a few moved vertices cost
// what their neighbourhood costs. The cut's vertices stay fixed, as on any hull, so every free
// vertex of the part has its whole star in it and the result conforms with the rest, which
// does not change. The part's regions are improved apart, as meshes of their own, at once on up
// to options.threads threads: the improvement never joins two regions (their common vertices
// are fixed, flips keep to one region), so each region gets the passes it would get in the
// part, except that contract_fraction counts the region's tetrahedra instead of the part's.
// Vertices keep their order; those a contraction removes are dropped, those a split adds come
// last, region by region. The report covers the part. `left_alone`, if given, receives the
// number of tetrahedra outside the part, which stay first in the mesh, in their order, and
// unchanged; the part's come after them.
TetImprovementReport improve_tet_mesh_near(TetMesh& mesh, const std::vector<int>& seeds, int rings,
                                           const TetImprovementOptions& options = {},
                                           std::size_t* left_alone = nullptr);

// Subvolume decomposition of the improvement: the mesh is cut into `blocks` slabs across the
// longest side of its box, at equal numbers of tetrahedra, and improve_tet_mesh runs on the
// slabs, each with its cut fixed as on a hull; then the tetrahedra within interface_rings of the
// cuts' vertices are improved, a cut's neighbourhood and region at a time, which mends what the
// cuts held still. Both go in waves of blocks_at_once pieces (0: options.threads), each cut out,
// improved on its share of the threads and put back before the next wave, so the work beside the
// mesh is bounded by a wave's pieces, not by the mesh. The pieces do not depend on the thread
// count or the waves, so neither does the result. Vertices keep their order as in improve_tet_mesh_near. The report adds the counts of
// the slabs and of the cuts' improvement, and summarises the whole mesh before and after.
// blocks <= 1: improve_tet_mesh.
TetImprovementReport improve_tet_mesh_in_blocks(TetMesh& mesh, int blocks, int interface_rings,
                                                const TetImprovementOptions& options = {}, int blocks_at_once = 0);

// improve_tet_mesh on each of `meshes` (the regions of one domain meshed apart, say), up to
// options.threads at once; every mesh gets the same result whatever the count. The report adds
// the counts and the seconds (so these are the sum over the meshes, not wall-clock time) and
// combines the quality summaries.
TetImprovementReport improve_tet_meshes(std::vector<TetMesh>& meshes, const TetImprovementOptions& options = {});

}  // namespace molmesh
