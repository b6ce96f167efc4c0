#pragma once
// The volume meshing stage shared by `molmesh mesh` and `molmesh run`: the outer sphere S0
// (paper section 4.2.1), active-site marking, TetGen's constrained Delaunay mesh of the solvent
// (and of the molecule, where asked), the quality improvement of paper section 5 (eq. 23 and
// edge contraction), the optional radial extension to S1 (eq. 17), and the invariant checks,
// with the JSON "volume" section that reports all of it.

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "mesher/molecule/molecule.hpp"
#include "mesher/tetmesh/active_sites.hpp"
#include "mesher/tetmesh/tet_improvement.hpp"
#include "mesher/tetmesh/tet_mesh.hpp"
#include "mesher/tetmesh/tet_quality.hpp"
#include "mesher/tetmesh/tetgen_mesher.hpp"
#include "surface_pipeline.hpp"

namespace molmesh::cli {

// How much of the mesh a run holds at once beside the mesh itself.
//   fast: the first improvement as improvement_blocks says, and the .msh written beside the final
//         checks (while_checking), so the mesh and Gmsh's copy of it are in memory together;
//   low:  the first improvement in low_memory_blocks blocks (unless improvement_blocks sets their
//         number), low_memory_blocks_at_once at a time, and the .msh written once the checks are done
//         (after_checks) with the mesh's tetrahedra spilled to disk (write_tet_msh_spilling), so
//         that Gmsh's copy is the only one; slower by the checks' time, which no longer overlaps
//         Gmsh's writing;
//   automatic: fast, unless the paper path's estimate for it would not fit in memory and low's
//         would.
enum class MemoryUse { automatic, fast, low };
const char* memory_use_name(MemoryUse use);

// The first improvement's blocks under MemoryUse::low: this many (fewer, down to two, where a
// block would hold under 2^18 tetrahedra), improved this many at a time whatever the thread count,
// so that the copies and stars beside the mesh are about a quarter of the mesh's. Each block and
// cut improved takes its share of the threads; more blocks would mean more cuts to mend (the five
// copies of 4jsv took 43 s for their first improvement in 8 blocks, 54 s in 26).
constexpr int low_memory_blocks = 8, low_memory_blocks_at_once = 2;
constexpr std::size_t low_memory_min_block_tetrahedra = std::size_t(1) << 18;

struct VolumeOptions {
  std::optional<double> outer_radius;  // Å; unset: outer_radius_factor × circumradius
  double outer_radius_factor = 3.0;
  double outer_edge = 0.0;  // Å; 0: max(0.2 R, 2 H) for S0's radius R and grid spacing H
  std::vector<ActiveSiteSpec> sites;   // boundary ids 10, 11, ...
  bool mesh_interior = true;
  TetgenOptions tetgen;                // mesh_interior and check_input are set from the above
  TetImprovementOptions improvement;   // no sweeps and no contraction: no improvement
  // The first improvement on this many slabs at once (improve_tet_mesh_in_blocks); 0: on the two
  // regions at once.
  int improvement_blocks = 0;
  // The surface vertices all stay on the flowed surface: none gives way where the surface is
  // thinner than a cell (paper path) or folds over a short edge (TetGen path), whatever that
  // leaves of the worst angle there.
  bool exact_surface = false;
  std::optional<double> extension_radius;  // Å; unset: extension_factor × circumradius
  double extension_factor = 0.0;           // 0 with no radius: no extension
  int extension_layers = 0;                // 0: the count that keeps the prisms closest to as tall as wide
  int threads = 0;                         // quality summaries (0: all cores)
  // Called once with the finished mesh while its checks and qualities are worked out on another
  // thread (volume_section), so that a writer of the mesh alone (Gmsh's, on one thread) runs
  // beside them; it must leave nothing in place until the checks have passed. The mesh does not
  // change during the call.
  std::function<void(const TetMesh&)> while_checking;
  // Called once, on the thread that works out the qualities, as soon as the mesh has passed its
  // checks and its qualities are known (while_checking may still be running): for a writer that
  // needs them. Like while_checking, it must leave nothing in place until the run succeeds.
  std::function<void(const TetMesh&, const std::vector<TetQualityFields>&)> with_qualities;
  // Under MemoryUse::low, called once instead of while_checking, after the checks and qualities
  // (and with_qualities) are done, with a mesh it may empty for the call (spill to disk) as long as
  // it puts it back as it was. Under low the qualities' fields are dropped once with_qualities has
  // had them, so VolumeResult::qualities.fields is then empty.
  std::function<void(TetMesh&)> after_checks;
  MemoryUse memory = MemoryUse::automatic;
  // Where `options` came from, for error messages: a parameter file names its entries, the
  // command line its options.
  std::string outer_radius_name = "--outer-radius";
  std::string extension_radius_name = "--extension-radius";
};

struct VolumeResult {
  TetMesh mesh;
  // The final mesh's: its summary, the improved mesh's (its first tetrahedra, before the
  // extension's) and the fields of every tetrahedron.
  MeshQualities qualities;
  std::vector<int> surface_face_ids;  // per triangle of the (welded) molecular surface: 1 or 10 + i
  std::optional<QualitySummary> quality_before_improvement;  // set when the improvement ran
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // of S0 (and S1)
  double circumradius = 0.0;     // of the molecular surface about `center`
  double outer_radius = 0.0;     // S0's
  double extension_radius = 0.0; // S1's (0: none)
  std::size_t outer_triangles = 0;
  nlohmann::json volume;  // the "volume" JSON section (checks, regions, boundaries, quality, ...)
  nlohmann::json sites;   // per active site: id, name, spec, faces, area_A2
  nlohmann::json timings; // seconds: outer_sphere, active_sites, check_surface, tetgen, improve, extend, quality
  MemoryUse memory = MemoryUse::fast;  // as the run went (never automatic)
};

// Meshes the volume of `surface` (built from `molecule` at grid spacing `spacing`) as `options`
// say. Welds surface vertices TetGen would merge (so `surface` changes). Throws InputError for
// options that cannot work (an outer sphere that does not enclose the surface, an active site
// with no triangle) and std::runtime_error when the finished mesh fails its invariant checks.
VolumeResult build_volume_mesh(const Molecule& molecule, SurfaceResult& surface, double spacing,
                               const VolumeOptions& options);

// The paper's path (--volume-mesher paper): the molecular surface and both regions from one
// octree (mesher/octree/octree_mesher.hpp), the surface flowed as in build_molecular_surface
// and the mesh's surface vertices placed on it, then the same improvement, extension and checks
// as build_volume_mesh. `surface` receives the surface stage's result.
VolumeResult build_octree_mesh(const Molecule& molecule, const SurfaceOptions& surface_options,
                               const VolumeOptions& options, SurfaceResult& surface);

// The paper path's molecular surface alone (`molmesh surface --contour octree`): the octree's
// contour, flowed and untangled exactly as build_octree_mesh does it for a mesh of both regions,
// which is the surface that volume mesh carries wherever its vertices reach it (all of them with
// --exact-surface, unless the JSON's short_of_target says otherwise). The octree's volume mesh
// is built on the way, since the surface is its boundary, and dropped; both regions, since the
// flips of the surface's quads follow the pyramids on both sides (without the molecule's, mache
// gets 12 flips instead of 4).
SurfaceResult build_octree_surface(const Molecule& molecule, const SurfaceOptions& surface_options);

// One line each for the improvement and the extension, when they ran.
void print_volume_stages(const nlohmann::json& volume);

}  // namespace molmesh::cli
