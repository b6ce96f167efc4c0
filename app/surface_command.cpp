// molmesh surface INPUT -o PREFIX: the molecular surface of a volume model as a triangle mesh,
// with per-vertex atom, residue and chain, in OFF/PLY/STL/VTU, and a JSON summary.

#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "json_output.hpp"
#include "mesher/surface/surface_io.hpp"
#include "resource_usage.hpp"
#include "stopwatch.hpp"
#include "structure_options.hpp"
#include "surface_pipeline.hpp"
#include "volume_pipeline.hpp"

namespace molmesh::cli {

namespace {

struct SurfaceArguments {
  StructureInput input;
  SurfaceOptions surface;
  OutputTarget output;
  std::vector<std::string> formats{"off", "ply", "stl", "vtu", "msh"};
  std::string contour = "dual";  // or "octree": the paper path's surface (build_octree_surface)
};

void run(const SurfaceArguments& args) {
  Stopwatch whole, clock;
  const Molecule molecule = args.input.read();
  const double read_seconds = clock.lap();
  SurfaceResult result = args.contour == "octree" ? build_octree_surface(molecule, args.surface)
                                                  : build_molecular_surface(molecule, args.surface);
  nlohmann::json timings = result.timings;
  timings["read"] = read_seconds;
  clock.lap();
  const VertexLabels labels = vertex_labels(molecule, result.owners);
  const nlohmann::json surface = surface_section(result);
  timings["classify_vertices"] = double(timings["classify_vertices"]) + clock.lap();

  const TriangleMesh& mesh = result.mesh;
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
                                  {"model", result.model_report},
                                  {"parameters",
                                   {{"spacing_A", args.surface.spacing},
                                    {"contour", args.contour},
                                    {"threads", args.surface.model.threads},
                                    {"flow_steps", args.surface.flow.steps},
                                    {"flow_step_scale", args.surface.flow.step_scale},
                                    {"flow_tangential_rate", args.surface.flow.tangential_rate},
                                    {"projection", args.surface.flow.project}}},
                                  {"surface", surface},
                                  {"component_filter", result.component_filter},
                                  {"chains", labels.chain_names},
                                  {"files", written},
                                  {"timings_s", timings},
                                  {"resources", resources_json(whole.lap())}};
  write_json(args.output.summary_path(), summary);
  const SurfaceFlowStatistics& flow = result.flow;
  std::printf("%zu vertices, %zu triangles, %zu components, area %.1f Å², volume %.1f Å³, %s\n",
              mesh.vertices.size(), mesh.triangles.size(), result.topology.components, double(surface["area_A2"]),
              double(surface["volume_A3"]),
              result.topology.closed_oriented_manifold() ? "closed oriented manifold" : "NOT a closed manifold");
  if (flow.steps > 0 || flow.projected)
    std::printf("flow: %d steps, aspect ratio min %.3f -> %.3f, mean %.3f -> %.3f, volume drift %.2e\n", flow.steps,
                flow.aspect_before.min, flow.aspect_after.min, flow.aspect_before.mean, flow.aspect_after.mean,
                flow.volume_drift_relative);
  print_resources(double(summary["resources"]["wall_s"]));
}

}  // namespace

void register_surface_command(CLI::App& app) {
  auto args = std::make_shared<SurfaceArguments>();
  auto* command = app.add_subcommand("surface", "Mesh the molecular surface (dual contouring of the volume model)");
  add_structure_options(*command, args->input);
  add_surface_options(command, args->surface);
  add_output_options(*command, args->output, "PREFIX.off/.ply/.stl/.vtu/.msh, PREFIX.json");
  command->add_option("--formats", args->formats, "Files to write: off, ply, stl, vtu, msh")
      ->capture_default_str()
      ->check(CLI::IsMember({"off", "ply", "stl", "vtu", "msh"}));
  command->add_option("--contour", args->contour,
                      "dual: adaptive dual contouring with its own repairs of pinched edges, creases and "
                      "valence-3 vertices; octree: the contour of the paper path's octree (labels repaired "
                      "to one vertex per cell, quads cut along their better diagonal), which is the molecular "
                      "surface of `molmesh mesh --volume-mesher paper` with the same options (and both regions)")
      ->capture_default_str()
      ->check(CLI::IsMember({"dual", "octree"}));
  command->callback([args] { run(*args); });
}

}  // namespace molmesh::cli
