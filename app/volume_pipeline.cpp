#include "volume_pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "mesher/core/error.hpp"
#include "mesher/core/memory_budget.hpp"
#include "mesher/core/mesh_ids.hpp"
#include "mesher/core/parallel.hpp"
#include "mesher/core/sort_unique.hpp"
#include "mesher/octree/octree_mesher.hpp"
#include "mesher/surface/vertex_atoms.hpp"
#include "mesher/tetmesh/cavity_remeshing.hpp"
#include "mesher/tetmesh/outer_sphere.hpp"
#include "mesher/tetmesh/radial_extension.hpp"
#include "mesher/tetmesh/surface_quads.hpp"
#include "mesher/tetmesh/tet_mesh_io.hpp"
#include "mesher/tetmesh/weld_vertices.hpp"
#include "model_options.hpp"
#include "stopwatch.hpp"
#include "tet_mesh_report.hpp"

namespace molmesh::cli {

namespace {

// The improvement's options and counts. Its quality_after is the caller's to add, from the final
// qualities, since the improvement does not summarise the mesh it leaves.
nlohmann::json improvement_json(const TetImprovementOptions& options, const TetImprovementReport& improved) {
  return {{"enabled", true},
          {"smoothing_sweeps", options.smoothing_sweeps},
          {"final_sweeps", options.final_sweeps},
          {"contract_fraction", options.contract_fraction},
          {"optimize_below_dihedral_deg", options.optimize_below_dihedral_deg},
          {"free_vertices", improved.free_vertices},
          {"moves", improved.moves},
          {"refused_moves", improved.refused_moves},
          {"optimized_moves", improved.optimized_moves},
          {"contraction_candidates", improved.contraction_candidates},
          {"contractions", improved.contractions},
          {"contractions_onto_fixed_vertices", improved.contractions_onto_fixed},
          {"removed_vertices", improved.removed_vertices},
          {"removed_tetrahedra", improved.removed_tetrahedra},
          {"flips_2_3", improved.flips_23},
          {"flips_3_2", improved.flips_32},
          {"edge_splits", improved.edge_splits},
          {"seconds",
           {{"setup", improved.setup_seconds},
            {"smoothing", improved.smoothing_seconds},
            {"contraction", improved.contraction_seconds},
            {"flips", improved.flip_seconds},
            {"quality_summaries", improved.summary_seconds}}},
          {"quality_before", quality_json(improved.before)}};
}

nlohmann::json extension_json(const RadialExtensionReport& extended, double circumradius) {
  return {{"enabled", true},
          {"inner_radius_A", extended.inner_radius},
          {"outer_radius_A", extended.outer_radius},
          {"radius_factor", extended.outer_radius / circumradius},
          {"layers", extended.layers},
          {"step_lengths_A", extended.step_lengths},
          {"added_vertices", extended.added_vertices},
          {"added_tetrahedra", extended.added_tetrahedra},
          {"added_volume_A3", extended.added_volume}};
}

// The regions must fill the polyhedral outer sphere (S0, or S1 after the extension), less the
// molecule when only the solvent is meshed, up to rounding: a check that catches lost or
// overlapping tetrahedra that conformity alone would not.
nlohmann::json check_volume_fill(const TetMesh& mesh, const TriangleMesh& molecular_surface, bool mesh_interior,
                                 const nlohmann::json& regions) {
  const double sphere_volume =
      enclosed_volume(tagged_surface(mesh, [](int id) { return id == mesh_ids::outer_boundary; }));
  double regions_volume = 0.0;
  for (const auto& [name, region] : regions.items()) regions_volume += double(region["volume_A3"]);
  const double expected = mesh_interior ? sphere_volume : sphere_volume - enclosed_volume(molecular_surface);
  const double relative_error = std::abs(regions_volume - expected) / expected;
  constexpr double tolerance = 1e-9;
  if (relative_error > tolerance)
    throw std::runtime_error("the volume mesh's regions do not fill the domain (relative error " +
                             std::to_string(relative_error) + ")");
  return {{"expected_A3", expected}, {"regions_A3", regions_volume}, {"relative_error", relative_error},
          {"tolerance", tolerance}};
}

// S0's and S1's radii from the options and the molecule's reach from the centre; InputError
// where S0 would not enclose the molecule or S1 not enclose S0.
void set_outer_radii(VolumeResult& result, double reach, const VolumeOptions& options) {
  result.outer_radius = options.outer_radius ? *options.outer_radius : options.outer_radius_factor * reach;
  if (result.outer_radius <= reach)
    throw InputError(options.outer_radius_name + " " + std::to_string(result.outer_radius) +
                     " Å does not enclose the molecule (it reaches " + std::to_string(reach) +
                     " Å from the centre); use a larger one, or the radius factor");
  result.extension_radius = options.extension_radius ? *options.extension_radius : options.extension_factor * reach;
  if (result.extension_radius > 0.0 && result.extension_radius <= result.outer_radius)
    throw InputError("the extension radius (" + options.extension_radius_name + ") " +
                     std::to_string(result.extension_radius) + " Å must exceed the outer sphere's radius " +
                     std::to_string(result.outer_radius) + " Å; use a larger one");
}

nlohmann::json site_json(const std::vector<ActiveSiteSpec>& sites, const nlohmann::json& boundaries) {
  nlohmann::json report = nlohmann::json::array();
  for (std::size_t s = 0; s < sites.size(); ++s) {
    const int id = mesh_ids::first_active_site + int(s);
    const std::string name = mesh_ids::boundary_name(id);
    const nlohmann::json boundary = boundaries.value(name, nlohmann::json{{"faces", 0}, {"area_A2", 0.0}});
    report.push_back({{"id", id}, {"name", name}, {"spec", sites[s].text}, {"faces", boundary["faces"]},
                      {"area_A2", boundary["area_A2"]}});
  }
  return report;
}


// With improvement_blocks, the vertex rings around the slabs' cuts improved after the slabs.
constexpr int block_interface_rings = 3;

// The first improvement's blocks for a mesh of `tetrahedra` (count 0: by region), and how many go
// at once (0: one per thread): the options', else under MemoryUse::low, low_memory_blocks.
struct ImprovementBlocks {
  int count = 0, at_once = 0;
};
ImprovementBlocks improvement_blocks(const VolumeOptions& options, MemoryUse memory, std::size_t tetrahedra) {
  if (memory != MemoryUse::low) return {options.improvement_blocks, 0};
  if (options.improvement_blocks > 0) return {options.improvement_blocks, low_memory_blocks_at_once};
  const std::size_t fitting = tetrahedra / low_memory_min_block_tetrahedra;
  return {int(std::clamp<std::size_t>(fitting, 2, low_memory_blocks)), low_memory_blocks_at_once};
}

nlohmann::json memory_json(MemoryUse memory, const ImprovementBlocks& blocks) {
  return {{"use", memory_use_name(memory)}, {"improvement_blocks", blocks.count},
          {"blocks_at_once", blocks.at_once > 0 ? nlohmann::json(blocks.at_once) : nlohmann::json("one per thread")}};
}

// The stages both volume meshers end with: the radial extension (after the improvement, so S0's
// vertices stay on S0 and the extension's prisms stay as built), the quality of every
// tetrahedron, the invariant checks and the JSON sections they report.
void finish_volume_mesh(VolumeResult& result, const TriangleMesh& molecular_surface, const VolumeOptions& options,
                        std::size_t improved_tets, Stopwatch& clock) {
  const bool low = result.memory == MemoryUse::low;
  nlohmann::json extension_report = {{"enabled", false}};
  if (result.extension_radius > 0.0) {
    RadialExtensionOptions extension;
    extension.outer_radius = result.extension_radius;
    extension.layers = options.extension_layers;
    extension.center = result.center;
    extension_report = extension_json(extend_radially(result.mesh, extension), result.circumradius);
    result.timings["extend"] = clock.lap();
  }
  VolumeSection section = volume_section(result.mesh, options.threads, low ? nullptr : options.while_checking,
                                         options.with_qualities, improved_tets);
  result.volume = std::move(section.json);
  result.qualities = std::move(section.qualities);
  if (!bool(result.volume["checks"]["ok"]))
    throw std::runtime_error("the volume mesh fails its invariant checks: " + result.volume["checks"].dump());
  if (low) {
    if (options.with_qualities) std::vector<TetQualityFields>().swap(result.qualities.fields);
    if (options.after_checks) options.after_checks(result.mesh);
  }
  result.volume["volume_check"] =
      check_volume_fill(result.mesh, molecular_surface, options.mesh_interior, result.volume["regions"]);
  result.volume["outer_sphere"] = {{"center_A", {result.center.x(), result.center.y(), result.center.z()}},
                                   {"radius_A", result.outer_radius},
                                   {"molecule_circumradius_A", result.circumradius},
                                   {"radius_factor", result.outer_radius / result.circumradius},
                                   {"triangles", result.outer_triangles}};
  result.volume["extension"] = extension_report;
  result.sites = site_json(options.sites, result.volume["boundaries"]);
}

// The rounds after the first improve the tetrahedra within this many vertex rings of the
// vertices the placement moved and of the corners of the tetrahedra still below the
// optimisation's bound; the rest of the mesh was improved already.
constexpr int later_round_rings = 3;

// After the rounds, the molecular surface's vertices at tetrahedra below this angle (the quality
// target) step off it, by up to this many cells, where that raises their stars' worst angle.
constexpr double surface_gives_way_below_dihedral_deg = 10.0;
constexpr double gives_way_reach = 0.5;
// Rounds of giving way and improving at most. A round's improvement mends the stepped vertices'
// stars and may leave a tetrahedron below the angle beside them, where another round helps: on
// 4jsv at 1 Å the rounds step 11, then 4, then no vertex, and one round alone leaves 6.5°.
constexpr int max_give_way_rounds = 4;

// The tetrahedra that may be below the optimisation's bound, in order: the mesh's first
// `settled` were left alone by the last round of the improvement, which took in every
// tetrahedron then below that bound (their corners were its seeds), so of those only the ones
// with a corner among the vertices `moved` since can be below it now. On `threads`.
std::vector<int> unsettled_tets(const TetMesh& mesh, std::size_t settled, const std::vector<int>& moved, int threads) {
  std::vector<char> is_moved(mesh.vertices.size(), 0);
  for (const int v : moved) is_moved[std::size_t(v)] = 1;
  constexpr std::size_t chunk = std::size_t(1) << 16;
  std::vector<std::vector<int>> found((mesh.tets.size() + chunk - 1) / chunk);
  parallel_for_chunks(mesh.tets.size(), chunk, threads, [&](std::size_t begin, std::size_t end) {
    std::vector<int>& out = found[begin / chunk];
    for (std::size_t t = begin; t < end; ++t) {
      const auto& tet = mesh.tets[t];
      if (t >= settled || is_moved[std::size_t(tet[0])] || is_moved[std::size_t(tet[1])] ||
          is_moved[std::size_t(tet[2])] || is_moved[std::size_t(tet[3])])
        out.push_back(int(t));
    }
  });
  std::vector<int> tets;
  for (const std::vector<int>& part : found) tets.insert(tets.end(), part.begin(), part.end());
  return tets;
}

// The corners below `end` of `tets`, sorted, each once.
std::vector<int> corners_below(const TetMesh& mesh, const std::vector<int>& tets, std::size_t end) {
  std::vector<int> corners;
  for (const int t : tets)
    for (const int v : mesh.tets[std::size_t(t)])
      if (std::size_t(v) < end) corners.push_back(v);
  sort_unique(corners);
  return corners;
}

// A later round of the improvement: the tetrahedra within later_round_rings vertex rings of the
// vertices `moved` since the last round and of the corners of the tetrahedra still below the
// optimisation's bound. `settled` (unsettled_tets) is the last round's, and becomes this one's.
void improve_around(TetMesh& mesh, const std::vector<int>& moved, TetImprovementOptions improvement,
                    std::size_t& settled) {
  const std::vector<int> poor = corners_below(
      mesh,
      tets_below_dihedral(mesh, improvement.optimize_below_dihedral_deg, unsettled_tets(mesh, settled, moved, improvement.threads),
                          improvement.threads),
      mesh.vertices.size());
  std::vector<int> seeds = moved;
  seeds.insert(seeds.end(), poor.begin(), poor.end());
  improvement.summarize_before = improvement.summarize_after = false;  // the report is not used
  sort_unique(seeds);
  improve_tet_mesh_near(mesh, seeds, later_round_rings, improvement, &settled);
}

// The molecular surface's vertices (the mesh's first `surface_vertices`) at tetrahedra below
// surface_gives_way_below_dihedral_deg, sorted. `settled` as in improve_around.
std::vector<int> surface_corners_of_poor_tets(const TetMesh& mesh, std::size_t surface_vertices,
                                              const TetImprovementOptions& improvement, std::size_t settled) {
  // The settled tetrahedra (unsettled_tets; no vertex has moved since the last round) are not
  // below the optimisation's bound, and so not below a lower one.
  const bool settled_are_above = surface_gives_way_below_dihedral_deg <= improvement.optimize_below_dihedral_deg;
  const double bound = surface_gives_way_below_dihedral_deg;
  const int threads = improvement.threads;
  return corners_below(mesh,
                       settled_are_above ? tets_below_dihedral(mesh, bound, unsettled_tets(mesh, settled, {}, threads), threads)
                                         : tets_below_dihedral(mesh, bound, threads),
                       surface_vertices);
}

// The molecular surface's vertices (the mesh's first `surface_vertices`) at tetrahedra below
// surface_gives_way_below_dihedral_deg step off the surface along the model's normal, up to
// gives_way_reach cells of spacing h, where that raises their stars' worst angle. Returns those
// that moved.
std::vector<int> give_way(TetMesh& mesh, std::size_t surface_vertices, const ImplicitModel& model, double h,
                          const TetImprovementOptions& improvement, std::size_t settled) {
  const std::vector<int> corners = surface_corners_of_poor_tets(mesh, surface_vertices, improvement, settled);
  const int threads = improvement.threads;
  std::vector<Eigen::Vector3d> normals;
  for (const int v : corners) {
    Eigen::Vector3d gradient;
    model.level(mesh.vertices[std::size_t(v)], gradient);
    normals.push_back(gradient.normalized());
  }
  return step_along_lines(mesh, corners, normals, gives_way_reach * h, threads);
}

// Cavities improved with `improvement` before they are judged, on its threads.
CavityRemeshingOptions cavity_options(const TetImprovementOptions& improvement) {
  CavityRemeshingOptions options;
  options.threads = improvement.threads;
  options.polish = improvement;
  return options;
}

// The molecular surface's vertices (the mesh's first flowed.size()) short of `flowed` go onto it
// by remeshing the tetrahedra around them (remesh_onto_targets). `settled` as in improve_around.
CavityRemeshingReport remesh_around_short_vertices(TetMesh& mesh, const std::vector<Eigen::Vector3d>& flowed,
                                                   const TetImprovementOptions& improvement, std::size_t& settled) {
  std::vector<int> short_vertices;
  std::vector<Eigen::Vector3d> targets;
  for (std::size_t v = 0; v < flowed.size(); ++v)
    if (mesh.vertices[v] != flowed[v]) {
      short_vertices.push_back(int(v));
      targets.push_back(flowed[v]);
    }
  std::vector<int> new_index;  // the surface's vertices come first and keep their indices
  return remesh_onto_targets(mesh, short_vertices, targets, cavity_options(improvement), new_index, &settled);
}

// The tetrahedra around the molecular surface's vertices (the mesh's first `surface_vertices`) at
// tetrahedra below surface_gives_way_below_dihedral_deg are remeshed with those vertices where
// they are, and taken where that raises the cavity's worst angle. `settled` as in improve_around.
CavityRemeshingReport remesh_around_poor_surface_tets(TetMesh& mesh, std::size_t surface_vertices,
                                                      const TetImprovementOptions& improvement, std::size_t& settled) {
  const std::vector<int> corners = surface_corners_of_poor_tets(mesh, surface_vertices, improvement, settled);
  std::vector<Eigen::Vector3d> where;
  for (const int v : corners) where.push_back(mesh.vertices[std::size_t(v)]);
  CavityRemeshingOptions options = cavity_options(improvement);
  options.max_rings = options.rings;  // a ring more took none more on 4jsv or on five copies of it
  std::vector<int> new_index;
  return remesh_onto_targets(mesh, corners, where, options, new_index, &settled);
}

nlohmann::json cavities_json(const CavityRemeshingReport& report) {
  return {{"cavities", report.cavities},
          {"remeshed", report.remeshed},
          {"vertices_placed", report.moved_vertices},
          {"removed_tetrahedra", report.removed_tetrahedra},
          {"added_tetrahedra", report.added_tetrahedra},
          {"removed_vertices", report.removed_vertices},
          {"added_vertices", report.added_vertices},
          {"min_new_dihedral_deg", report.remeshed > 0 ? nlohmann::json(report.min_new_dihedral_deg) : nlohmann::json()}};
}

// What mend_surface_slivers did: the cavities remeshed around the poor tetrahedra at the
// molecular surface, the surface vertices that gave way per round, and the time of each.
struct SurfaceSliverMending {
  CavityRemeshingReport cavities;
  std::vector<std::size_t> gave_way;
  int improvement_rounds = 0;  // improve_around after either
  double cavity_seconds = 0.0, give_way_seconds = 0.0;
};

// The tetrahedra below surface_gives_way_below_dihedral_deg with corners on the molecular surface
// (the mesh's first `surface_vertices`), which the improvement cannot mend since it never moves
// those corners: the tetrahedra around them are remeshed where that raises their worst angle;
// where one still remains, its surface corners give way (unless exact_surface), up to
// max_give_way_rounds times. A round of the improvement follows each step. `settled` as in
// improve_around; the times are laps of `clock`.
SurfaceSliverMending mend_surface_slivers(TetMesh& mesh, std::size_t surface_vertices, const ImplicitModel& model,
                                          double h, const TetImprovementOptions& improvement, bool exact_surface,
                                          std::size_t& settled, Stopwatch& clock) {
  SurfaceSliverMending mending;
  mending.cavities = remesh_around_poor_surface_tets(mesh, surface_vertices, improvement, settled);
  if (mending.cavities.remeshed > 0) {
    improve_around(mesh, mending.cavities.reworked_vertices, improvement, settled);
    ++mending.improvement_rounds;
  }
  mending.cavity_seconds = clock.lap();
  // No cavity means no such tetrahedron, and then nothing to give way either.
  if (mending.cavities.cavities == 0) return mending;
  for (int round = 0; round < (exact_surface ? 0 : max_give_way_rounds); ++round) {
    const std::vector<int> stepped = give_way(mesh, surface_vertices, model, h, improvement, settled);
    if (stepped.empty()) break;
    mending.gave_way.push_back(stepped.size());
    improve_around(mesh, stepped, improvement, settled);
    ++mending.improvement_rounds;
  }
  mending.give_way_seconds = clock.lap();
  return mending;
}

// Refuses, before TetGen runs, a mesh that would not fit: its tetrahedra follow the surface's
// vertices, and a volume bound adds those that fill the meshed region.
void check_tetgen_memory(const TriangleMesh& surface, const TriangleMesh& sphere, const VolumeOptions& options) {
  double tetrahedra = estimated_tetrahedra(surface.vertices.size(), options.mesh_interior);
  std::string basis = "about " + std::to_string(std::size_t(tetrahedra)) + " tetrahedra from " +
                      std::to_string(surface.vertices.size()) + " surface vertices";
  if (options.tetgen.max_volume > 0.0) {
    const double meshed = enclosed_volume(sphere) - (options.mesh_interior ? 0.0 : enclosed_volume(surface));
    const double bounded = tetrahedra_for_volume_bound(meshed, options.tetgen.max_volume);
    tetrahedra += bounded;
    basis += " and " + std::to_string(std::size_t(bounded)) + " more under the volume bound";
  }
  check_memory_budget("the volume mesh", volume_mesh_bytes(tetrahedra), basis,
                      "use a coarser spacing, mesh the solvent only, a larger surface size factor or volume bound");
}

}  // namespace

const char* memory_use_name(MemoryUse use) {
  switch (use) {
    case MemoryUse::fast: return "fast";
    case MemoryUse::low: return "low";
    default: return "auto";
  }
}

VolumeResult build_volume_mesh(const Molecule& molecule, SurfaceResult& surface, double spacing,
                               const VolumeOptions& options) {
  Stopwatch clock;
  VolumeResult result;
  result.center = molecule_center(molecule);
  const double r = circumradius(surface.mesh.vertices, result.center);
  result.circumradius = r;
  set_outer_radii(result, r, options);
  double edge = options.outer_edge > 0.0 ? options.outer_edge : std::max(0.2 * result.outer_radius, 2.0 * spacing);
  // TetGen keeps S0's triangles (-Y), and the tetrahedra on them are taller than regular: at the
  // bound's regular edge they reached 1.9 times the bound on mAChE, at 0.7 of it none exceeded it.
  if (options.tetgen.max_volume > 0.0)
    edge = std::min(edge, 0.7 * regular_tetrahedron_edge(options.tetgen.max_volume));
  const TriangleMesh sphere = geodesic_sphere(result.center, result.outer_radius, edge);
  result.outer_triangles = sphere.triangles.size();
  result.timings["outer_sphere"] = clock.lap();

  const WeldReport weld = weld_surface_vertices(surface, vertex_weld_tolerance(sphere));
  result.surface_face_ids = mark_active_sites(surface.mesh, options.sites, molecule, surface.owners);
  result.timings["active_sites"] = clock.lap();
  check_meshable(surface.mesh, sphere);
  result.timings["check_surface"] = clock.lap();

  check_tetgen_memory(surface.mesh, sphere, options);
  TetgenOptions tetgen = options.tetgen;
  tetgen.mesh_interior = options.mesh_interior;
  tetgen.check_input = false;  // check_meshable above did it, with errors that name the problem
  tetgen.threads = options.threads;
  TetgenReport tetgen_report;
  // The regions stay apart through the improvement, which never moves a molecular-surface
  // vertex, so the two can be meshed and improved at once and merged after.
  std::vector<TetMesh> regions = tetgen_region_meshes(surface.mesh, result.surface_face_ids, sphere, tetgen, &tetgen_report);
  result.timings["tetgen"] = clock.lap();

  TetImprovementOptions improvement = options.improvement;
  improvement.threads = options.threads;
  // The improved mesh is summarised from the final qualities below, not in a pass of its own.
  improvement.summarize_after = false;
  nlohmann::json improvement_report = {{"enabled", false}};
  const bool improve = improvement.smoothing_sweeps > 0 || improvement.contract_fraction > 0.0;
  TetImprovementReport improved;
  // TetGen's own estimate above is not calibrated for the low path, so automatic means fast here.
  result.memory = options.memory == MemoryUse::low ? MemoryUse::low : MemoryUse::fast;
  std::size_t tetrahedra = 0;
  for (const TetMesh& region : regions) tetrahedra += region.tets.size();
  const ImprovementBlocks blocks = improvement_blocks(options, result.memory, tetrahedra);
  if (improve && blocks.count == 0) {
    improved = improve_tet_meshes(regions, improvement);
    result.timings["improve"] = clock.lap();
  }
  result.mesh = merge_conforming_meshes(regions, surface.mesh.vertices.size());
  regions.clear();
  result.timings["merge_regions"] = clock.lap();
  if (improve && blocks.count > 0) {
    improved = improve_tet_mesh_in_blocks(result.mesh, blocks.count, block_interface_rings, improvement, blocks.at_once);
    result.timings["improve"] = clock.lap();
  }
  if (improve) {
    improvement_report = improvement_json(improvement, improved);
    result.quality_before_improvement = improved.before;
    // Where the surface folds over a short edge, a tetrahedron with all four corners on it stays
    // flat whatever the improvement does.
    const std::size_t surface_vertices = surface.mesh.vertices.size();
    std::size_t settled = 0;
    const SurfaceSliverMending mended = mend_surface_slivers(result.mesh, surface_vertices, *surface.model, spacing,
                                                             improvement, options.exact_surface, settled, clock);
    if (mended.cavities.cavities > 0) improvement_report["cavities_around_poor_tetrahedra"] = cavities_json(mended.cavities);
    improvement_report["surface_vertices_giving_way"] = mended.gave_way;
    // Giving way moves vertices only; the surface's connectivity, and so its topology, stays.
    if (!mended.gave_way.empty())
      for (std::size_t v = 0; v < surface_vertices; ++v) surface.mesh.vertices[v] = result.mesh.vertices[v];
    result.timings["remesh_cavities"] = mended.cavity_seconds;
    result.timings["give_way"] = mended.give_way_seconds;
  }
  const std::size_t improved_tets = result.mesh.tets.size();

  finish_volume_mesh(result, surface.mesh, options, improved_tets, clock);  // the extension appends its tetrahedra
  if (improve) improvement_report["quality_after"] = quality_json(result.qualities.prefix);
  result.volume["mesher"] = "tetgen";
  result.volume["outer_sphere"]["edge_length_target_A"] = edge;
  result.volume["outer_sphere"]["inscribed_radius_A"] = inscribed_radius(sphere, result.center);
  result.volume["tetgen"] = {{"switches", tetgen_report.switches},
                             {"region_seeds", tetgen_report.region_seeds},
                             {"hole_seeds", tetgen_report.hole_seeds},
                             {"steiner_points", tetgen_report.steiner_points},
                             {"reoriented_tetrahedra", tetgen_report.reoriented_tetrahedra},
                             {"region_blocks", tetgen_report.blocks}};
  result.volume["welded_surface_vertices"] = weld.merged_vertices;
  result.volume["memory"] = memory_json(result.memory, blocks);
  result.volume["improvement"] = improvement_report;
  result.timings["quality"] = clock.lap();
  return result;
}

namespace {

// The radius the molecule reaches from `center` on the sample grid: the farthest inside sample
// plus one spacing, which bounds the surface contoured between the samples.
double sampled_reach(const NarrowBandGrid& samples, const Eigen::Vector3d& center) {
  const GridSpec& spec = samples.spec;
  double reach = 0.0;
  for (std::size_t i = 0; i < spec.counts[0]; ++i)
    for (std::size_t j = 0; j < spec.counts[1]; ++j)
      for (std::size_t k = 0; k < spec.counts[2]; ++k)
        if (samples.inside[spec.index(i, j, k)]) reach = std::max(reach, (spec.point(i, j, k) - center).norm());
  if (reach == 0.0) throw InputError("no grid sample lies inside the molecule; use a finer --spacing");
  return reach + spec.spacing;
}

// The quality the improved mesh's tetrahedra must keep where vertices short of the flowed surface
// try again: high for those with no free corner, since the improvement cannot mend a tetrahedron
// whose four corners are all surface vertices; a little lower for the others, which the next
// round of the improvement mends. On 4jsv at 1 Å the lower floor leaves 18 vertices short of the
// flowed surface instead of 33 at 0.3 for all, at the same worst angle (10.36°); at 0.1, 16
// short and 10.21°; at the first placement's 0.02, 15 short and 7.07°.
constexpr double second_placement_floor = 0.2;
constexpr double second_placement_floor_without_free_corner = 0.3;
// Then those within a twentieth of a cell of it go onto it wherever every tetrahedron stays
// positive (so that a sphere's vertices all lie on it, say); the next round of the improvement
// mends what that flattens, where a free vertex can move. Every placement ends by untangling
// (vertex_placement.hpp), which puts the vertices still short on their targets wherever the free
// vertices around them can move to leave a valid mesh.
constexpr double last_placement_floor = 1e-3;
constexpr double last_placement_reach = 0.05;
// The first placement of the molecular surface ends its passes once one brings fewer than this
// fraction of the vertices still short onto the flowed surface; the untangling takes those left.
// On 4jsv at 1 Å its 149,054 vertices leave 9,476, then 2,681, 2,525, 2,489, ... short, and from
// the ninth pass on 2,473 stay short through the last of thirty, each pass relaxing some 22,000
// vertices around them. The later placements move a few vertices each, with cheap passes that
// all may help, and go on while any vertex moves.
constexpr double first_placement_min_pass_progress = 0.01;
// Improvement rounds at most: the first, and one after each placement that leaves vertices short.
// On mache at 1 Å the last vertices reach the flowed surface in the fifth.
constexpr int max_improvement_rounds = 5;
// Stars whose worst dihedral angle is at least this are not relocated in the octree's mesh: its
// tetrahedra from uniform cubes have 60 and 90 degree dihedral angles, those across a level
// change a little less.
constexpr double octree_settled_dihedral_deg = 35.0;

// improve_tet_mesh on each region apart, at once on two threads: the improvement never moves a
// vertex of the molecular surface, which the regions share as their first `shared` vertices.
TetImprovementReport improve_by_region(TetMesh& mesh, std::size_t shared, const TetImprovementOptions& options) {
  std::vector<TetMesh> regions = split_regions(mesh, shared, options.threads);
  const TetImprovementReport report = improve_tet_meshes(regions, options);
  mesh = merge_conforming_meshes(regions, shared);
  return report;
}

nlohmann::json placement_json(const VertexPlacementReport& report) {
  return {{"vertices", report.vertices},
          {"short_of_target", report.short_of_target},
          {"max_shortfall_A", report.max_shortfall},
          {"passes", report.passes},
          {"untangled", report.untangled},
          {"untangling_moves", report.untangling_moves}};
}

nlohmann::json octree_json(const OctreeMeshReport& report, const OctreeMeshOptions& options) {
  nlohmann::json leaves = nlohmann::json::array();
  for (const auto& [edge, count] : report.leaves_by_edge) leaves.push_back({{"edge_A", edge}, {"leaves", count}});
  return {{"root_level", report.root_level},
          {"finest_edge_A", report.finest_edge},
          {"outer_edge_A", report.outer_edge},
          {"grading", options.grading},
          {"refinement_balls", options.refinement_regions.size()},
          {"leaves_by_edge", leaves},
          {"minimal_edges", report.minimal_edges},
          {"molecular_sign_change_edges", report.molecular_sign_changes},
          {"sphere_sign_change_edges", report.sphere_sign_changes}};
}

nlohmann::json label_json(const ManifoldLabelReport& report) {
  return {{"inside_samples", report.inside_points},
          {"removed_speck_samples", report.removed_specks},
          {"filled_bubble_samples", report.filled_bubble_points},
          {"joined_samples", report.joined_points},
          {"repaired_cells", report.repaired_cells},
          {"off_narrow_band_lookups", report.off_band_lookups}};
}

nlohmann::json narrow_band_json(const NarrowBandGrid& samples) {
  const std::size_t bricks = samples.bricks[0] * samples.bricks[1] * samples.bricks[2];
  return {{"brick_edge_samples", NarrowBandGrid::brick_edge},
          {"bricks", bricks},
          {"bricks_in_band", samples.bricks_in_band()},
          {"bytes", samples.bytes()},
          {"dense_grid_bytes", samples.spec.size() * sizeof(double)}};
}

}  // namespace

// The paper path's first stages: the sample grid, the octree's mesh of both regions with the
// molecular surface's vertices at their cells' centres, and that surface contoured, flowed (with
// the flips of its quads' diagonals, which the volume follows) and untangled: the surface the
// volume's vertices then go onto. Fills `surface` (model, mesh, flow, owners, topology, label
// repairs, timings) and `result` (centre, radii, timings).
struct OctreeSurfaceStage {
  OctreePrimalMesh primal;
  OctreeMeshOptions octree;
  std::size_t recut_quads = 0;
  OctreeMeshExtent extent;  // what sets the mesh's size, for its estimate
  MemoryUse memory = MemoryUse::fast;  // how the volume mesh is to be held (octree_memory_use)
  nlohmann::json narrow_band;
};

// What the caller makes of the octree's mesh, which sets the memory it will need at its peak.
enum class OctreeMeshUse { surface_only, volume_mesh };

// Refuses, before the octree is built, a mesh that would not fit (estimated_octree_tetrahedra),
// and returns how the volume mesh is to be held: `requested`, or under automatic, low where
// fast's estimate would not fit and low's would (with a note saying so).
MemoryUse octree_memory_use(const Molecule& molecule, const OctreeMeshExtent& extent, OctreeMeshUse use,
                            MemoryUse requested) {
  const double tetrahedra = estimated_octree_tetrahedra(extent);
  const bool volume_mesh = use == OctreeMeshUse::volume_mesh;
  const std::string what = std::string(volume_mesh ? "the volume mesh" : "the octree's mesh") + " of " +
                           std::to_string(molecule.atoms.size()) + " atoms";
  const std::string basis = "about " + std::to_string(std::size_t(tetrahedra)) + " tetrahedra from " +
                            std::to_string(extent.crossing_edges) + " crossings of the sample grid's edges by the surface";
  std::string fix = std::string("use a coarser --spacing (the tetrahedra fall with its square)") +
                    (volume_mesh && extent.mesh_interior ? ", mesh the solvent only (--no-interior)" : "") +
                    " or a smaller structure";
  if (!volume_mesh) {
    check_memory_budget(what, octree_extraction_bytes(tetrahedra), basis, fix);
    return MemoryUse::fast;
  }
  const double fast = octree_volume_mesh_bytes(tetrahedra), low = octree_low_memory_mesh_bytes(tetrahedra);
  const double available = available_memory_bytes();
  if (requested == MemoryUse::automatic) {
    if (fast <= available) return MemoryUse::fast;
    check_memory_budget(what, low, basis + ", meshed in blocks and written with its tetrahedra on disk", fix);
    std::printf("note: %s would need about %.3g GB held as fast as it goes; it is meshed in blocks and written with "
                "its tetrahedra on disk instead, in about %.3g GB (--memory low)\n",
                what.c_str(), fast / 1e9, low / 1e9);
    return MemoryUse::low;
  }
  if (requested == MemoryUse::fast && low <= available) fix = "use --memory low, or " + fix;
  check_memory_budget(what, requested == MemoryUse::low ? low : fast, basis, fix);
  return requested;
}

// The octree mesh's extent as the stage's options set it; `crossings` from the sample grid.
OctreeMeshExtent octree_mesh_extent(std::size_t crossings, const OctreeMeshOptions& octree, double h,
                                    const VolumeResult& result, const VolumeOptions& options) {
  OctreeMeshExtent extent;
  extent.crossing_edges = crossings;
  extent.mesh_interior = octree.mesh_interior;
  extent.outer_radius = octree.outer_radius;
  extent.outer_edge = h * double(1 << octree_outer_level(h, octree.outer_cell));
  extent.finest_edge = h;
  for (const auto& ball : octree.refinement_regions) extent.refinement_radii.push_back(ball.radius);
  if (result.extension_radius > 0.0)  // S0's edges are about the outer cells'
    extent.extension_layers = options.extension_layers > 0 ? options.extension_layers
                                                           : default_extension_layers(result.outer_radius,
                                                                                      result.extension_radius,
                                                                                      extent.outer_edge);
  return extent;
}

OctreeSurfaceStage octree_surface_stage(const Molecule& molecule, const SurfaceOptions& surface_options,
                                        const VolumeOptions& options, OctreeMeshUse use, SurfaceResult& surface,
                                        VolumeResult& result, Stopwatch& clock) {
  if (surface_options.coarsening_levels > 0)
    throw InputError("--coarsen-levels does not apply to the octree's contour (--volume-mesher paper, --contour "
                     "octree), which contours the molecular surface at the finest level; leave it out");
  if (surface_options.min_component_volume > 0.0)
    throw InputError("--min-component-volume does not apply to the octree's contour (--volume-mesher paper, "
                     "--contour octree), which drops specks of a single sample and cavities holding no whole cell "
                     "only; leave it out");
  const int threads = options.threads;
  surface = SurfaceResult{};
  surface.model = build_model(molecule, surface_options.model, surface.model_report);
  surface.timings["model"] = clock.lap();
  const double h = surface_options.spacing;
  const GridSpec grid = grid_covering(surface.model->bounding_box(), h, 2.0 * h);
  check_memory_budget("the sample grid of " + std::to_string(molecule.atoms.size()) + " atoms",
                      narrow_band_bytes_without_values(grid, threads) + narrow_band_values_bytes(grid.size()) +
                          label_repair_bytes(grid.size()),
                      std::to_string(grid.size()) + " grid points",
                      "use a coarser --spacing (memory falls with its cube) or a smaller structure");
  OctreeSurfaceStage stage;
  const NarrowBandGrid samples = sample_narrow_band(*surface.model, grid, threads);
  stage.narrow_band = narrow_band_json(samples);
  surface.timings["sample"] = clock.lap();
  const std::size_t crossings = sign_change_edges(samples.spec, samples.inside);

  result.center = molecule_center(molecule);
  const double reach = sampled_reach(samples, result.center);
  set_outer_radii(result, reach, options);

  OctreeMeshOptions& octree = stage.octree;
  octree.center = result.center;
  octree.outer_radius = result.outer_radius;
  octree.outer_cell = options.outer_edge > 0.0 ? options.outer_edge : std::max(0.2 * result.outer_radius, 2.0 * h);
  octree.mesh_interior = options.mesh_interior;
  for (const auto& ball : refinement_spheres(molecule, surface_options.refinement_regions))
    octree.refinement_regions.push_back({ball.center, ball.radius});
  octree.labels.fill_cavities = surface_options.drop_cavities;
  octree.labels.fill_cavities_without_a_cell = !surface_options.keep_subresolution_components;
  octree.threads = threads;
  stage.extent = octree_mesh_extent(crossings, octree, h, result, options);
  stage.memory = octree_memory_use(molecule, stage.extent, use, options.memory);
  stage.primal = octree_primal_mesh(*surface.model, samples, octree);
  OctreePrimalMesh& primal = stage.primal;
  result.timings["octree_mesh"] = clock.lap();

  surface.mesh = std::move(primal.molecular_surface);
  surface.aspect_contoured = aspect_ratio_statistics(surface.mesh);
  SurfaceFlowOptions flow = surface_options.flow;
  flow.threads = threads;
  std::size_t& recut_quads = stage.recut_quads;
  if (surface_options.flip_edges) {
    // The octree cut each surface quad along the better diagonal for the contoured corners; the
    // flips around the flow may recut it for the flowed ones, and the volume follows. No other
    // edge flips, since no other has a volume flip to match.
    std::vector<SurfaceQuad> quads = surface_quads(primal.mesh, mesh_ids::molecular_surface);
    EdgeFlipOptions flips;
    flips.may_flip = QuadDiagonals(quads);
    surface.flow = improve_surface_with_flips(surface.mesh, flow, *surface.model, surface.edge_flips, flips);
    std::vector<std::size_t> triangle_of_face(primal.mesh.boundary_faces.size(), 0);
    for (std::size_t f = 0, t = 0; f < primal.mesh.boundary_faces.size(); ++f)
      if (primal.mesh.boundary_ids[f] == mesh_ids::molecular_surface) triangle_of_face[f] = t++;
    recut_quads = follow_quad_cuts(primal.mesh, quads, surface.mesh, triangle_of_face);
    for (std::size_t f = 0; f < primal.mesh.boundary_faces.size(); ++f)  // the same corners, the surface's rotation
      if (primal.mesh.boundary_ids[f] == mesh_ids::molecular_surface)
        primal.mesh.boundary_faces[f] = surface.mesh.triangles[triangle_of_face[f]];
  } else {
    surface.flow = improve_surface(surface.mesh, flow, surface.model.get());
  }
  surface.timings["flow"] = clock.lap();
  if (surface.flow.self_intersections_after > 0) {
    // The flow keeps the intersections the contouring made; the octree's positions of the
    // surface's vertices are faces of its valid tetrahedra, so the surface is embedded there.
    const std::vector<Eigen::Vector3d> embedded(primal.mesh.vertices.begin(),
                                                primal.mesh.vertices.begin() + std::ptrdiff_t(surface.mesh.vertices.size()));
    const SurfaceUntanglingReport untangled =
        remove_self_intersections(surface.mesh, embedded, flow.aspect_ratio_floor, 2, threads);
    surface.flow.self_intersections_after = untangled.pairs_after;
    surface.untangling = {{"pairs_before", untangled.pairs_before},
                          {"returned_vertices", untangled.returned_vertices},
                          {"vertices_left_off_the_flowed_surface", untangled.left_off},
                          {"pairs_after", untangled.pairs_after}};
    surface.timings["untangle"] = clock.lap();
  }
  surface.owners = owning_atoms(molecule, surface.mesh.vertices, threads);
  surface.timings["classify_vertices"] = clock.lap();
  // The later stages move the surface's vertices only, so its topology is final here.
  surface.topology = surface_topology(surface.mesh);
  surface.self_intersecting_pairs = surface.flow.self_intersections_after;
  surface.component_filter = label_json(primal.report.labels);
  return stage;
}

VolumeResult build_octree_mesh(const Molecule& molecule, const SurfaceOptions& surface_options,
                               const VolumeOptions& options, SurfaceResult& surface) {
  if (options.tetgen.max_volume > 0.0)
    throw InputError("the volume bound (--max-volume, or Max volume in a parameter file) applies to TetGen's mesh; "
                     "the paper path's octree sets its own sizes, so leave the bound out or use --volume-mesher tetgen");
  Stopwatch clock;
  const int threads = options.threads;
  const double h = surface_options.spacing;
  VolumeResult result;
  OctreeSurfaceStage stage =
      octree_surface_stage(molecule, surface_options, options, OctreeMeshUse::volume_mesh, surface, result, clock);
  OctreePrimalMesh& primal = stage.primal;
  const OctreeMeshOptions& octree = stage.octree;
  const std::size_t recut_quads = stage.recut_quads;
  result.surface_face_ids = mark_active_sites(surface.mesh, options.sites, molecule, surface.owners);
  for (std::size_t f = 0, t = 0; f < primal.mesh.boundary_faces.size(); ++f)
    if (primal.mesh.boundary_ids[f] == mesh_ids::molecular_surface) primal.mesh.boundary_ids[f] = result.surface_face_ids[t++];
  result.timings["active_sites"] = clock.lap();

  // The molecular surface's vertices go from their cells' centres to the flowed surface.
  const std::vector<Eigen::Vector3d> flowed = surface.mesh.vertices;
  VertexPlacementOptions placement;
  placement.threads = threads;
  VertexPlacementOptions second_placement = placement, last_placement = placement;
  placement.min_pass_progress = first_placement_min_pass_progress;
  second_placement.quality_floor = second_placement_floor;
  second_placement.floor_without_free_corner = second_placement_floor_without_free_corner;
  last_placement.quality_floor = last_placement_floor;
  const VertexPlacementReport on_surface = place_vertices(primal.mesh, 0, flowed, placement);
  result.timings["place_surfaces"] = clock.lap();

  TetImprovementOptions improvement = options.improvement;
  improvement.threads = threads;
  // The octree's tetrahedra away from the surfaces come from cubes and are near regular.
  improvement.settled_min_dihedral_deg = octree_settled_dihedral_deg;
  // A contraction onto a surface vertex leaves tetrahedra whose four corners are all on the
  // surface, which nothing mends after; the octree's pyramids have their apexes cleared from the
  // surface already. Without it, mache at 1 Å goes from 9.79° to 10.25°.
  improvement.contract_to_fixed = false;
  nlohmann::json improvement_report = {{"enabled", false}};
  result.memory = stage.memory;
  const ImprovementBlocks blocks = improvement_blocks(options, result.memory, primal.mesh.tets.size());
  VertexPlacementReport after_improvement = on_surface;
  std::size_t improved_tets = 0;  // the improved mesh's, before the extension adds its own
  if (improvement.smoothing_sweeps > 0 || improvement.contract_fraction > 0.0) {
    // The improved mesh is summarised from the final qualities below, after the later rounds.
    TetImprovementOptions first_round = improvement;
    first_round.summarize_after = false;
    TetImprovementReport improved =
        blocks.count > 0
            ? improve_tet_mesh_in_blocks(primal.mesh, blocks.count, block_interface_rings, first_round, blocks.at_once)
            : improve_by_region(primal.mesh, primal.surface_vertices, first_round);
    int improvement_rounds = 1;
    std::size_t settled_tets = 0;  // unsettled_tets: the first round leaves poor tetrahedra anywhere
    std::vector<std::size_t> short_after_placements;  // per later round
    nlohmann::json cavities_report = nullptr;
    result.quality_before_improvement = improved.before;
    result.timings["improve"] = clock.lap();
    // The improvement's flips, splits and moves change the tetrahedra that held vertices short
    // of the flowed surface. Those try again, first keeping every star's worst quality at a
    // high floor or at what it was, then, within a twentieth of a cell, going wherever every
    // tetrahedron stays positive; and the next round of the improvement, around what moved and
    // what is still poor, mends what that flattened. The improvement keeps the surface's
    // vertices first and in order.
    for (int round = 1; round < max_improvement_rounds && after_improvement.short_of_target > 0; ++round) {
      const std::vector<Eigen::Vector3d> before_placement = primal.mesh.vertices;
      after_improvement = place_vertices(primal.mesh, 0, flowed, second_placement);
      if (after_improvement.short_of_target > 0) {
        std::vector<Eigen::Vector3d> near = flowed;
        for (std::size_t v = 0; v < near.size(); ++v)
          if ((primal.mesh.vertices[v] - near[v]).norm() > last_placement_reach * h) near[v] = primal.mesh.vertices[v];
        const int passes = after_improvement.passes + place_vertices(primal.mesh, 0, near, last_placement).passes;
        after_improvement = placement_shortfall(primal.mesh, 0, flowed);
        after_improvement.passes = passes;
      }
      result.timings["place_surfaces_again"] = result.timings.value("place_surfaces_again", 0.0) + clock.lap();
      short_after_placements.push_back(after_improvement.short_of_target);
      std::vector<int> moved;
      for (std::size_t v = 0; v < before_placement.size(); ++v)
        if (primal.mesh.vertices[v] != before_placement[v]) moved.push_back(int(v));
      if (moved.empty()) break;
      improve_around(primal.mesh, moved, improvement, settled_tets);
      ++improvement_rounds;
      result.timings["improve_again"] = result.timings.value("improve_again", 0.0) + clock.lap();
    }
    // The vertices still short go onto the flowed surface where the tetrahedra around them,
    // tetrahedralised anew, have room; the next round mends the new tetrahedra.
    if (after_improvement.short_of_target > 0) {
      const CavityRemeshingReport remeshed = remesh_around_short_vertices(primal.mesh, flowed, improvement, settled_tets);
      cavities_report = cavities_json(remeshed);
      const int passes = after_improvement.passes;
      after_improvement = placement_shortfall(primal.mesh, 0, flowed);
      after_improvement.passes = passes;
      result.timings["remesh_cavities"] = result.timings.value("remesh_cavities", 0.0) + clock.lap();
      if (remeshed.remeshed > 0) {
        improve_around(primal.mesh, remeshed.reworked_vertices, improvement, settled_tets);
        ++improvement_rounds;
        result.timings["improve_again"] = result.timings.value("improve_again", 0.0) + clock.lap();
      }
    }
    // Where the flowed surface is thinner than the cells, a tetrahedron between its vertices and
    // the lattice stays flat whatever the improvement does. The tetrahedra around it are remeshed
    // where that helps (on 4jsv at 1 Å, one cavity of two, and 5 vertices give way instead of 7);
    // then its surface corners give way. The improvement keeps the surface's vertices first and in
    // order, so the shortfall is measured once after.
    const SurfaceSliverMending mended = mend_surface_slivers(primal.mesh, primal.surface_vertices, *surface.model, h,
                                                             improvement, options.exact_surface, settled_tets, clock);
    nlohmann::json poor_cavities_report = nullptr;
    if (mended.cavities.cavities > 0) poor_cavities_report = cavities_json(mended.cavities);
    const std::vector<std::size_t>& gave_way = mended.gave_way;
    improvement_rounds += mended.improvement_rounds;
    if (!gave_way.empty()) {
      const int passes = after_improvement.passes;
      after_improvement = placement_shortfall(primal.mesh, 0, flowed);
      after_improvement.passes = passes;
    }
    result.timings["remesh_cavities"] = result.timings.value("remesh_cavities", 0.0) + mended.cavity_seconds;
    result.timings["give_way"] = mended.give_way_seconds;
    improved_tets = primal.mesh.tets.size();
    improvement_report = improvement_json(improvement, improved);
    improvement_report["rounds"] = improvement_rounds;
    improvement_report["short_after_placements"] = short_after_placements;
    improvement_report["surface_vertices_giving_way"] = gave_way;
    improvement_report["cavities_remeshed"] = cavities_report;
    improvement_report["cavities_around_poor_tetrahedra"] = poor_cavities_report;
  }
  for (std::size_t v = 0; v < surface.mesh.vertices.size(); ++v) surface.mesh.vertices[v] = primal.mesh.vertices[v];
  result.mesh = std::move(primal.mesh);
  result.circumradius = circumradius(surface.mesh.vertices, result.center);
  result.outer_triangles = std::size_t(
      std::count(result.mesh.boundary_ids.begin(), result.mesh.boundary_ids.end(), mesh_ids::outer_boundary));

  finish_volume_mesh(result, surface.mesh, options, improved_tets, clock);  // the extension appends its tetrahedra
  if (improved_tets > 0) improvement_report["quality_after"] = quality_json(result.qualities.prefix);
  result.volume["mesher"] = "paper";
  result.volume["memory"] = memory_json(result.memory, blocks);
  result.volume["octree"] = octree_json(primal.report, octree);
  result.volume["octree"]["recut_surface_quads"] = recut_quads;
  result.volume["octree"]["grid_crossing_edges"] = stage.extent.crossing_edges;
  result.volume["octree"]["narrow_band"] = stage.narrow_band;
  result.volume["octree"]["estimated_tetrahedra"] = std::llround(estimated_octree_tetrahedra(stage.extent));
  result.volume["octree"]["placement"] = {
      {"molecular_surface", placement_json(on_surface)},
      {"molecular_surface_after_improvement", placement_json(after_improvement)},
      {"inner_sphere", placement_json(primal.report.sphere_placement)},
      {"lattice_points_cleared_from_surface", placement_json(primal.report.cleared_lattice)}};
  result.volume["octree"]["sphere_layer"] = {{"inner_radius_A", primal.report.sphere_layer.inner_radius},
                                             {"added_tetrahedra", primal.report.sphere_layer.added_tetrahedra}};
  result.volume["improvement"] = improvement_report;
  result.timings["quality"] = clock.lap();
  return result;
}

SurfaceResult build_octree_surface(const Molecule& molecule, const SurfaceOptions& surface_options) {
  Stopwatch clock;
  VolumeOptions options;
  options.threads = surface_options.model.threads;
  SurfaceResult surface;
  VolumeResult result;
  octree_surface_stage(molecule, surface_options, options, OctreeMeshUse::surface_only, surface, result, clock);
  surface.timings["octree_mesh"] = result.timings["octree_mesh"];
  return surface;
}

void print_volume_stages(const nlohmann::json& volume) {
  const auto& improvement = volume["improvement"];
  if (bool(improvement["enabled"])) {
    const auto& before = improvement["quality_before"];
    const auto& after = improvement["quality_after"];
    std::printf("improvement: %zu moves, %zu contractions, %zu flips and edge splits; min dihedral %.2f -> %.2f°, Joe-Liu min %.3f -> %.3f, "
                "mean %.3f -> %.3f\n",
                std::size_t(improvement["moves"]), std::size_t(improvement["contractions"]),
                std::size_t(improvement["flips_2_3"]) + std::size_t(improvement["flips_3_2"]) +
                    std::size_t(improvement["edge_splits"]),
                double(before["min_dihedral_deg"]), double(after["min_dihedral_deg"]), double(before["min_joe_liu"]),
                double(after["min_joe_liu"]), double(before["mean_joe_liu"]), double(after["mean_joe_liu"]));
  }
  const auto& extension = volume["extension"];
  if (bool(extension["enabled"]))
    std::printf("extension: S0 %.1f Å -> S1 %.1f Å in %d layers, %zu tetrahedra added\n",
                double(extension["inner_radius_A"]), double(extension["outer_radius_A"]), int(extension["layers"]),
                std::size_t(extension["added_tetrahedra"]));
}

}  // namespace molmesh::cli
