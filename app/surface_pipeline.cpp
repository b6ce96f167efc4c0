#include "surface_pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "mesher/core/error.hpp"
#include "mesher/core/memory_budget.hpp"
#include "mesher/volume/narrow_band_grid.hpp"
#include "mesher/surface/dual_contouring.hpp"
#include "mesher/surface/edge_flips.hpp"
#include "mesher/surface/self_intersection.hpp"
#include "mesher/surface/vertex_atoms.hpp"
#include "mesher/tetmesh/active_sites.hpp"
#include "stopwatch.hpp"

namespace molmesh::cli {

namespace {

// How far the refinement region of selected residues reaches beyond their atoms' radii, Å: past a
// probe-sized gap, so that the surface over them is covered whichever atom owns it.
constexpr double residue_region_margin = 3.0;

// Removes internal cavities (components enclosing negative volume) and components enclosing
// less than the minimum volume, as asked, and components below the grid's resolution, enclosing
// less than a cube of half the spacing: a bubble of the model between samples shows as a few
// triangles around one sample (on mache at 0.9 Å a cavity of about 1 Å³ came out as 8 triangles
// enclosing 0.001 Å³), too flat for any tetrahedron of quality. Reports what went.
TriangleMesh filter_components(const TriangleMesh& mesh, const SurfaceOptions& options, nlohmann::json& report) {
  const std::vector<SurfaceComponent> components = surface_components(mesh);
  const double resolution_volume = options.keep_subresolution_components ? 0.0 : std::pow(0.5 * options.spacing, 3);
  std::vector<bool> drop(components.size(), false);
  std::size_t cavities = 0, dropped = 0, below_resolution = 0;
  for (std::size_t c = 0; c < components.size(); ++c) {
    const bool cavity = components[c].volume < 0.0;
    const double volume = std::abs(components[c].volume);
    cavities += cavity;
    const bool unresolved = volume < resolution_volume;
    below_resolution += unresolved && volume >= options.min_component_volume && !(options.drop_cavities && cavity);
    drop[c] = (options.drop_cavities && cavity) || volume < options.min_component_volume || unresolved;
    dropped += drop[c];
  }
  report = {{"components_found", components.size()},
            {"cavities_found", cavities},
            {"components_dropped", dropped},
            {"components_dropped_below_resolution", below_resolution}};
  if (dropped == components.size() && !components.empty())
    throw InputError("every surface component was filtered out (largest encloses " +
                     std::to_string(std::abs(components.front().volume)) +
                     " Å³); lower --min-component-volume, or use a finer --spacing (components enclosing less than "
                     "(spacing/2)³ are below the grid's resolution)");
  return dropped == 0 ? mesh : without_components(mesh, components, drop);
}

// "0.5 Å".
std::string format_length(double angstrom) {
  char text[32];
  std::snprintf(text, sizeof text, "%g Å", angstrom);
  return text;
}

// The flow's statistics over two rounds: where the first started, where the second ended.
SurfaceFlowStatistics chained_flow_statistics(const SurfaceFlowStatistics& first, const SurfaceFlowStatistics& second) {
  SurfaceFlowStatistics both = second;
  both.steps = first.steps + second.steps;
  both.halved_moves = first.halved_moves + second.halved_moves;
  both.frozen_vertices = first.frozen_vertices + second.frozen_vertices;
  both.reverted_vertices = first.reverted_vertices + second.reverted_vertices;
  both.volume_before = first.volume_before;
  both.area_before = first.area_before;
  both.aspect_before = first.aspect_before;
  both.self_intersections_before = first.self_intersections_before;
  both.max_level_set_distance_before = first.max_level_set_distance_before;
  both.volume_after_flow = first.volume_after_flow;
  both.flow_volume_drift_relative = first.flow_volume_drift_relative;
  both.max_component_drift_relative = std::max(first.max_component_drift_relative, second.max_component_drift_relative);
  if (both.volume_before != 0.0) both.volume_drift_relative = (both.volume_after - both.volume_before) / both.volume_before;
  both.max_displacement = first.max_displacement + second.max_displacement;  // a bound
  both.seconds = first.seconds + second.seconds;
  return both;
}

// NaN (not computed) is written as null.
nlohmann::json number_or_null(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); }

}  // namespace

SurfaceFlowStatistics improve_surface_with_flips(TriangleMesh& mesh, const SurfaceFlowOptions& options,
                                                 const ImplicitModel& model, std::size_t& flips,
                                                 const EdgeFlipOptions& flip_options) {
  EdgeFlipOptions flipping = flip_options;
  flipping.threads = options.threads;
  // Flips keep the surface's shape, but on a thin neck a flipped edge can still pass through the
  // sheet opposite; such flips are all undone, since the flow keeps crossings it starts from.
  // The flow counts the crossings it starts from; the contoured surface's need counting only
  // when there are some.
  const TriangleMesh contoured = mesh;
  flips = flip_edges_for_aspect_ratio(mesh, flipping);
  SurfaceFlowStatistics first = improve_surface(mesh, options, &model);
  if (flips > 0 && first.self_intersections_before > 0 &&
      first.self_intersections_before >
          self_intersections(contoured, std::numeric_limits<std::size_t>::max(), options.threads).size()) {
    mesh = contoured;
    flips = 0;
    first = improve_surface(mesh, options, &model);
  }
  if (options.steps == 0) return first;
  const TriangleMesh flowed = mesh;
  const std::size_t more = flip_edges_for_aspect_ratio(mesh, flipping);
  if (more == 0) return first;
  SurfaceFlowOptions settle = options;
  settle.steps = std::max(1, options.steps / 4);
  const SurfaceFlowStatistics second = improve_surface(mesh, settle, &model);
  if (second.self_intersections_after > first.self_intersections_after) {
    mesh = flowed;
    return first;
  }
  flips += more;
  return chained_flow_statistics(first, second);
}


// The balls of the refinement regions: a sphere as given, or every atom of the selected residues
// grown by residue_region_margin, which covers the surface over them whichever atom owns it.
std::vector<DualContouringOptions::Sphere> refinement_spheres(const Molecule& molecule,
                                                              const std::vector<std::string>& specs) {
  std::vector<DualContouringOptions::Sphere> spheres;
  for (const std::string& text : specs) {
    const ActiveSiteSpec spec = parse_active_site(text, "--refine-region");
    if (spec.kind == ActiveSiteSpec::Kind::all)
      throw InputError("--refine-region all would keep the finest level everywhere: use --coarsen-levels 0 instead");
    if (spec.kind == ActiveSiteSpec::Kind::sphere) {
      spheres.push_back({spec.center, spec.radius});
      continue;
    }
    const std::size_t before = spheres.size();
    for (const Atom& atom : molecule.atoms)
      if (residues_select_atom(spec, atom)) spheres.push_back({atom.position, atom.radius + residue_region_margin});
    if (spheres.size() == before)
      throw InputError("--refine-region '" + text + "' selects no atom; check its residue numbers and chain");
  }
  return spheres;
}

void add_surface_options(CLI::App* command, SurfaceOptions& options) {
  add_model_options(*command, options.model);
  command->add_option("--spacing", options.spacing, "Grid spacing H in Å (the finest mesh scale)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  command->add_flag("--drop-cavities", options.drop_cavities, "Leave out internal cavities (inward-facing components)");
  command->add_option("--min-component-volume", options.min_component_volume,
                      "Leave out components enclosing less than this volume, Å³")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  command->add_flag("--keep-subresolution-components", options.keep_subresolution_components,
                    "Keep components enclosing less than (spacing/2)³, which are otherwise left out as below the "
                    "grid's resolution (a bubble between samples, meshed as a few flat triangles); with "
                    "--volume-mesher paper, keep cavities that hold no whole grid cell, which otherwise fill");
  command->add_option("--flow-steps", options.flow.steps,
                      "Steps of the surface diffusion flow with mass-centre term (paper eqs. 18-22), followed by "
                      "projection onto the model's level set; 0 leaves the contoured surface as it is")
      ->capture_default_str()
      ->check(CLI::Range(0, 10000));
  command->add_option("--flow-step-scale", options.flow.step_scale,
                      "Flow time step per vertex, tau = scale * (mean edge length)^4")
      ->capture_default_str()
      ->check(CLI::Range(1e-6, 100.0));
  command->add_option("--flow-tangential-rate", options.flow.tangential_rate,
                      "Fraction of the tangential move to the mass centre made per flow step")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  command->add_option("--coarsen-levels", options.coarsening_levels,
                      "Adaptive contouring (paper section 4.1): cells up to 2^L times the spacing where the surface "
                      "is simple and flat within --coarsen-tolerance; 0 keeps every cell at the spacing")
      ->capture_default_str()
      ->check(CLI::Range(0, max_coarsening_levels));
  command->add_option("--coarsen-tolerance", options.coarsening_tolerance,
                      "Largest distance between a coarsened cell's vertex and the tangent plane at any finest-level "
                      "crossing in it, Å")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  command->add_option("--refine-region", options.refinement_regions,
                      "Keep the finest level where the surface meets this region (repeatable): sphere:x,y,z,r (Å) "
                      "or residues:[CHAIN:]N1,N2,... (their atoms grown by " +
                          std::to_string(int(residue_region_margin)) + " Å)");
  command->add_flag("!--no-edge-flips", options.flip_edges,
                    "Keep the contoured connectivity instead of flipping edges, before and after the flow, to "
                    "raise the worst triangles' aspect ratio and to unfold folded ones");
  command->add_flag("!--no-projection", options.flow.project,
                    "Leave the vertices where the flow puts them instead of projecting them back onto the model's "
                    "level set");
}

SurfaceResult build_molecular_surface(const Molecule& molecule, const SurfaceOptions& options) {
  SurfaceResult result;
  Stopwatch clock;
  std::unique_ptr<ImplicitModel> model = build_model(molecule, options.model, result.model_report);
  result.model = std::move(model);
  result.timings["model"] = clock.lap();

  DualContouringOptions contouring;
  contouring.threads = options.model.threads;
  contouring.coarsening_levels = options.coarsening_levels;
  contouring.coarsening_tolerance = options.coarsening_tolerance;
  contouring.refinement_regions = refinement_spheres(molecule, options.refinement_regions);
  if (!contouring.refinement_regions.empty() && options.coarsening_levels == 0)
    throw InputError("--refine-region only matters with --coarsen-levels 1 or more (without it the whole surface "
                     "is at the finest level already)");
  const GridSpec grid = grid_covering(result.model->bounding_box(), options.spacing, 2.0 * options.spacing);
  const std::string what =
      "the surface of " + std::to_string(molecule.atoms.size()) + " atoms at spacing " + format_length(options.spacing);
  check_memory_budget(what, sample_signs_bytes(grid, contouring.threads), std::to_string(grid.size()) + " grid points",
                      "use a coarser --spacing (memory falls with its cube) or a smaller structure");
  contouring.before_contouring = [&](std::size_t crossings) {
    check_memory_budget(what, sample_signs_bytes(grid, contouring.threads) + surface_bytes(crossings),
                        std::to_string(crossings) + " crossings of the grid's edges by the surface",
                        "use a coarser --spacing (memory falls with its square) or a smaller structure");
  };
  DualContouringReport contoured;
  result.mesh =
      filter_components(dual_contour(*result.model, grid, contouring, &contoured), options, result.component_filter);
  result.timings["contour"] = clock.lap();
  nlohmann::json cells = nlohmann::json::array();
  for (const auto& [size, count] : contoured.surface_cells_by_size)
    cells.push_back({{"edge_A", size * options.spacing}, {"cells", count}});
  result.adaptivity = {{"coarsening_levels", options.coarsening_levels},
                       {"coarsening_tolerance_A", options.coarsening_tolerance},
                       {"refinement_regions", options.refinement_regions},
                       {"refinement_balls", contouring.refinement_regions.size()},
                       {"coarse_cells_refined_for_regions", contoured.refined_for_regions},
                       {"grid_sign_change_edges", contoured.sign_change_edges},
                       {"surface_cells_by_size", cells}};
  result.contour_repairs = {{"separated_pinched_edges", contoured.separated_pinches},
                            {"vertices_moved_off_creases", contoured.retreated_vertices},
                            {"vertices_of_three_triangles_removed", contoured.removed_valence_three}};

  result.aspect_contoured = aspect_ratio_statistics(result.mesh);
  SurfaceFlowOptions flow = options.flow;
  flow.threads = options.model.threads;
  result.flow = options.flip_edges ? improve_surface_with_flips(result.mesh, flow, *result.model, result.edge_flips)
                                   : improve_surface(result.mesh, flow, result.model.get());
  result.timings["flow"] = clock.lap();

  result.owners = owning_atoms(molecule, result.mesh.vertices, options.model.threads);
  result.timings["classify_vertices"] = clock.lap();

  result.topology = surface_topology(result.mesh);
  result.self_intersecting_pairs = result.flow.self_intersections_after;
  result.timings["check"] = clock.lap();
  return result;
}

double surface_stage_seconds(const SurfaceResult& result) {
  double seconds = 0.0;
  for (const auto& [stage, value] : result.timings.items()) seconds += double(value);
  return seconds;
}

nlohmann::json aspect_ratio_json(const AspectRatioStatistics& statistics) {
  return {{"min", statistics.min},
          {"mean", statistics.mean},
          {"histogram_bins", statistics.histogram.size()},
          {"histogram", statistics.histogram}};
}

nlohmann::json surface_section(const SurfaceResult& result) {
  const TriangleMesh& mesh = result.mesh;
  const SurfaceTopology& topology = result.topology;
  const SurfaceFlowStatistics& flow = result.flow;
  nlohmann::json surface = {{"vertices", mesh.vertices.size()},
                            {"triangles", mesh.triangles.size()},
                            {"area_A2", surface_area(mesh)},
                            {"volume_A3", enclosed_volume(mesh)},
                            {"components", topology.components},
                            {"genus_per_component", topology.component_genus},
                            {"triangles_per_component", topology.component_triangles},
                            {"closed_oriented_manifold", topology.closed_oriented_manifold()},
                            {"boundary_edges", topology.boundary_edges},
                            {"non_manifold_edges", topology.non_manifold_edges},
                            {"non_manifold_vertices", topology.non_manifold_vertices},
                            {"self_intersecting_pairs", result.self_intersecting_pairs},
                            {"aspect_ratio", aspect_ratio_json(flow.aspect_after)}};
  surface["max_level_set_distance_A"] = number_or_null(flow.max_level_set_distance);
  if (!result.adaptivity.is_null()) surface["adaptivity"] = result.adaptivity;
  if (!result.contour_repairs.is_null()) surface["contour_repairs"] = result.contour_repairs;
  surface["aspect_ratio_contoured"] = aspect_ratio_json(result.aspect_contoured);
  surface["edge_flips"] = result.edge_flips;
  if (!result.untangling.is_null()) surface["untangling"] = result.untangling;
  surface["flow"] = {{"steps", flow.steps},
                     {"halved_moves", flow.halved_moves},
                     {"frozen_vertices", flow.frozen_vertices},
                     {"reverted_vertices", flow.reverted_vertices},
                     {"volume_before_A3", flow.volume_before},
                     {"volume_after_flow_A3", flow.volume_after_flow},
                     {"volume_after_A3", flow.volume_after},
                     {"volume_drift_relative", flow.volume_drift_relative},
                     {"flow_volume_drift_relative", flow.flow_volume_drift_relative},
                     {"max_component_volume_drift_relative", flow.max_component_drift_relative},
                     {"area_before_A2", flow.area_before},
                     {"area_after_A2", flow.area_after},
                     {"aspect_ratio_before", aspect_ratio_json(flow.aspect_before)},
                     {"aspect_ratio_after", aspect_ratio_json(flow.aspect_after)},
                     {"max_displacement_A", flow.max_displacement},
                     {"self_intersecting_pairs_before", flow.self_intersections_before},
                     {"projected", flow.projected},
                     {"max_level_set_distance_before_A", number_or_null(flow.max_level_set_distance_before)}};
  return surface;
}

WeldReport weld_surface_vertices(SurfaceResult& result, double tolerance) {
  WeldReport weld;
  std::vector<std::size_t> kept;
  TriangleMesh welded = weld_close_vertices(result.mesh, tolerance, &weld, &kept);
  if (weld.merged_vertices == 0) return weld;
  std::vector<std::size_t> owners(kept.size());
  for (std::size_t v = 0; v < kept.size(); ++v) owners[v] = result.owners[kept[v]];
  result.owners = std::move(owners);
  result.mesh = std::move(welded);
  result.topology = surface_topology(result.mesh);
  return weld;
}

}  // namespace molmesh::cli
