#include "volume_pipeline.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "mesher/core/error.hpp"
#include "mesher/core/memory_budget.hpp"
#include "mesher/core/mesh_ids.hpp"
#include "mesher/tetmesh/outer_sphere.hpp"
#include "mesher/tetmesh/radial_extension.hpp"
#include "mesher/tetmesh/tet_mesh_io.hpp"
#include "mesher/tetmesh/weld_vertices.hpp"
#include "stopwatch.hpp"
#include "tet_mesh_report.hpp"

namespace molmesh::cli {

namespace {

nlohmann::json improvement_json(const TetImprovementOptions& options, const TetImprovementReport& improved) {
  return {{"enabled", true},
          {"smoothing_sweeps", options.smoothing_sweeps},
          {"final_sweeps", options.final_sweeps},
          {"contract_fraction", options.contract_fraction},
          {"free_vertices", improved.free_vertices},
          {"moves", improved.moves},
          {"refused_moves", improved.refused_moves},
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
          {"quality_before", quality_json(improved.before)},
          {"quality_after", quality_json(improved.after)}};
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

}  // namespace

VolumeResult build_volume_mesh(const Molecule& molecule, SurfaceResult& surface, double spacing,
                               const VolumeOptions& options) {
  Stopwatch clock;
  VolumeResult result;
  result.center = molecule_center(molecule);
  const double r = circumradius(surface.mesh.vertices, result.center);
  result.circumradius = r;
  result.outer_radius = options.outer_radius ? *options.outer_radius : options.outer_radius_factor * r;
  if (result.outer_radius <= r)
    throw InputError(options.outer_radius_name + " " + std::to_string(result.outer_radius) +
                     " Å does not enclose the molecular surface (it reaches " + std::to_string(r) +
                     " Å from the centre); use a larger one, or the radius factor");
  result.extension_radius = options.extension_radius ? *options.extension_radius : options.extension_factor * r;
  if (result.extension_radius > 0.0 && result.extension_radius <= result.outer_radius)
    throw InputError("the extension radius (" + options.extension_radius_name + ") " +
                     std::to_string(result.extension_radius) + " Å must exceed the outer sphere's radius " +
                     std::to_string(result.outer_radius) + " Å; use a larger one");
  const double edge = options.outer_edge > 0.0 ? options.outer_edge : std::max(0.2 * result.outer_radius, 2.0 * spacing);
  const TriangleMesh sphere = geodesic_sphere(result.center, result.outer_radius, edge);
  result.outer_triangles = sphere.triangles.size();
  result.timings["outer_sphere"] = clock.lap();

  const WeldReport weld = weld_surface_vertices(surface, vertex_weld_tolerance(sphere));
  result.surface_face_ids = mark_active_sites(surface.mesh, options.sites, molecule, surface.owners);
  result.timings["active_sites"] = clock.lap();
  check_meshable(surface.mesh, sphere);
  result.timings["check_surface"] = clock.lap();

  const double tetrahedra = estimated_tetrahedra(surface.mesh.vertices.size(), options.mesh_interior);
  check_memory_budget("the volume mesh", volume_mesh_bytes(tetrahedra),
                      "about " + std::to_string(std::size_t(tetrahedra)) + " tetrahedra from " +
                          std::to_string(surface.mesh.vertices.size()) + " surface vertices",
                      "use a coarser spacing, mesh the solvent only, or a larger surface size factor");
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
  nlohmann::json improvement_report = {{"enabled", false}};
  if (improvement.smoothing_sweeps > 0 || improvement.contract_fraction > 0.0) {
    const TetImprovementReport improved = improve_tet_meshes(regions, improvement);
    improvement_report = improvement_json(improvement, improved);
    result.quality_before_improvement = improved.before;
    result.timings["improve"] = clock.lap();
  }
  result.mesh = merge_conforming_meshes(regions, surface.mesh.vertices.size());
  regions.clear();
  result.timings["merge_regions"] = clock.lap();

  // After the improvement, so S0's vertices stay on S0 and the extension's prisms stay as built.
  nlohmann::json extension_report = {{"enabled", false}};
  if (result.extension_radius > 0.0) {
    RadialExtensionOptions extension;
    extension.outer_radius = result.extension_radius;
    extension.layers = options.extension_layers;
    extension.center = result.center;
    extension_report = extension_json(extend_radially(result.mesh, extension), r);
    result.timings["extend"] = clock.lap();
  }

  result.qualities = tet_qualities(result.mesh, options.threads);
  result.volume = volume_section(result.mesh, result.qualities);
  if (!bool(result.volume["checks"]["ok"]))
    throw std::runtime_error("the volume mesh fails its invariant checks: " + result.volume["checks"].dump());
  result.volume["volume_check"] =
      check_volume_fill(result.mesh, surface.mesh, options.mesh_interior, result.volume["regions"]);
  result.volume["mesher"] = "tetgen";
  result.volume["outer_sphere"] = {{"center_A", {result.center.x(), result.center.y(), result.center.z()}},
                                   {"radius_A", result.outer_radius},
                                   {"molecule_circumradius_A", r},
                                   {"radius_factor", result.outer_radius / r},
                                   {"edge_length_target_A", edge},
                                   {"triangles", sphere.triangles.size()},
                                   {"inscribed_radius_A", inscribed_radius(sphere, result.center)}};
  result.volume["tetgen"] = {{"switches", tetgen_report.switches},
                             {"region_seeds", tetgen_report.region_seeds},
                             {"hole_seeds", tetgen_report.hole_seeds},
                             {"steiner_points", tetgen_report.steiner_points},
                             {"reoriented_tetrahedra", tetgen_report.reoriented_tetrahedra},
                             {"region_blocks", tetgen_report.blocks}};
  result.volume["welded_surface_vertices"] = weld.merged_vertices;
  result.volume["improvement"] = improvement_report;
  result.volume["extension"] = extension_report;
  result.sites = site_json(options.sites, result.volume["boundaries"]);
  result.timings["quality"] = clock.lap();
  return result;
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
