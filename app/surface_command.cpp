// molmesh surface INPUT -o PREFIX: the molecular surface of a volume model as a triangle mesh,
// with per-vertex atom, residue and chain, in OFF/PLY/STL/VTU, and a JSON summary.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "json_output.hpp"
#include "mesher/core/error.hpp"
#include "mesher/surface/dual_contouring.hpp"
#include "mesher/surface/self_intersection.hpp"
#include "mesher/surface/surface_io.hpp"
#include "mesher/surface/vertex_atoms.hpp"
#include "model_options.hpp"
#include "stopwatch.hpp"
#include "structure_options.hpp"

namespace molmesh::cli {

namespace {

struct SurfaceArguments {
  StructureInput input;
  ModelChoice model;
  OutputTarget output;
  double spacing = 1.0;
  std::vector<std::string> formats{"off", "ply", "stl", "vtu", "msh"};
  bool drop_cavities = false;
  double min_component_volume = 0.0;  // Å^3
};

// Removes internal cavities (components enclosing negative volume) and components enclosing
// less than the minimum volume, as asked; reports what went.
TriangleMesh filter_components(const TriangleMesh& mesh, const SurfaceArguments& args, nlohmann::json& report) {
  const std::vector<SurfaceComponent> components = surface_components(mesh);
  std::vector<bool> drop(components.size(), false);
  std::size_t cavities = 0, dropped = 0;
  for (std::size_t c = 0; c < components.size(); ++c) {
    const bool cavity = components[c].volume < 0.0;
    cavities += cavity;
    drop[c] = (args.drop_cavities && cavity) || std::abs(components[c].volume) < args.min_component_volume;
    dropped += drop[c];
  }
  report = {{"components_found", components.size()}, {"cavities_found", cavities}, {"components_dropped", dropped}};
  if (dropped == components.size() && !components.empty())
    throw InputError("every surface component was filtered out; lower --min-component-volume (largest component "
                     "encloses " + std::to_string(std::abs(components.front().volume)) + " Å³)");
  return dropped == 0 ? mesh : without_components(mesh, components, drop);
}

nlohmann::json aspect_ratio_summary(const std::vector<double>& ratios) {
  constexpr int bins = 10;
  std::vector<std::size_t> histogram(bins, 0);
  double sum = 0.0, lowest = 1.0;
  for (double r : ratios) {
    ++histogram[std::min(bins - 1, int(r * bins))];
    sum += r;
    lowest = std::min(lowest, r);
  }
  return {{"min", lowest},
          {"mean", ratios.empty() ? 0.0 : sum / double(ratios.size())},
          {"histogram_bins", bins},
          {"histogram", histogram}};
}

nlohmann::json surface_summary(const TriangleMesh& mesh, const SurfaceTopology& topology) {
  return {{"vertices", mesh.vertices.size()},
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
          {"self_intersecting_pairs", self_intersections(mesh).size()},
          {"aspect_ratio", aspect_ratio_summary(triangle_aspect_ratios(mesh))}};
}

void run(const SurfaceArguments& args) {
  Stopwatch clock;
  nlohmann::json timings;
  const Molecule molecule = args.input.read();
  timings["read"] = clock.lap();
  nlohmann::json model_report;
  const auto model = build_model(molecule, args.model, model_report);
  timings["model"] = clock.lap();

  DualContouringOptions options;
  options.threads = args.model.threads;
  const GridSpec grid = grid_covering(model->bounding_box(), args.spacing, 2.0 * args.spacing);
  nlohmann::json filtering;
  const TriangleMesh mesh = filter_components(dual_contour(*model, grid, options), args, filtering);
  timings["contour"] = clock.lap();
  const VertexLabels labels = vertex_labels(molecule, owning_atoms(molecule, mesh.vertices, args.model.threads));
  timings["classify_vertices"] = clock.lap();
  const SurfaceTopology topology = surface_topology(mesh);
  const nlohmann::json surface = surface_summary(mesh, topology);
  timings["check"] = clock.lap();

  std::vector<std::string> written;
  for (const auto& format : args.formats) {
    const std::string path = args.output.prefix + "." + format;
    if (format == "off") write_off(path, mesh);
    if (format == "ply") write_ply(path, mesh, &labels);
    if (format == "stl") write_stl(path, mesh);
    if (format == "vtu") write_vtu(path, mesh, &labels);
    if (format == "msh") write_surface_msh(path, mesh);
    written.push_back(path);
  }
  timings["write"] = clock.lap();

  const nlohmann::json summary = {{"molecule", describe_molecule(molecule)},
                                  {"model", model_report},
                                  {"parameters", {{"spacing_A", args.spacing}, {"threads", args.model.threads}}},
                                  {"surface", surface},
                                  {"component_filter", filtering},
                                  {"chains", labels.chain_names},
                                  {"files", written},
                                  {"timings_s", timings}};
  const std::string json_path = args.output.summary_path();
  write_json(json_path, summary);
  std::printf("%zu vertices, %zu triangles, %zu components, area %.1f Å², volume %.1f Å³, %s\n",
              mesh.vertices.size(), mesh.triangles.size(), topology.components, double(surface["area_A2"]),
              double(surface["volume_A3"]),
              topology.closed_oriented_manifold() ? "closed oriented manifold" : "NOT a closed manifold");
}

}  // namespace

void register_surface_command(CLI::App& app) {
  auto args = std::make_shared<SurfaceArguments>();
  auto* command = app.add_subcommand("surface", "Mesh the molecular surface (dual contouring of the volume model)");
  add_structure_options(*command, args->input);
  add_model_options(*command, args->model);
  add_output_options(*command, args->output, "PREFIX.off/.ply/.stl/.vtu/.msh, PREFIX.json");
  command->add_option("--spacing", args->spacing, "Grid spacing H in Å (the finest mesh scale)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  command->add_option("--formats", args->formats, "Files to write: off, ply, stl, vtu, msh")
      ->capture_default_str()
      ->check(CLI::IsMember({"off", "ply", "stl", "vtu", "msh"}));
  command->add_flag("--drop-cavities", args->drop_cavities, "Leave out internal cavities (inward-facing components)");
  command->add_option("--min-component-volume", args->min_component_volume,
                      "Leave out components enclosing less than this volume, Å³")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  command->callback([args] { run(*args); });
}

}  // namespace molmesh::cli
