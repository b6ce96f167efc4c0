// molmesh quality MESH.msh: quality statistics (dihedral angles, Joe-Liu, radius ratio, with
// histograms), region volumes, boundary areas and invariant checks of any tetrahedral Gmsh mesh.

#include <memory>

#include "commands.hpp"
#include "json_output.hpp"
#include "mesher/tetmesh/tet_mesh_io.hpp"
#include "mesher/tetmesh/tet_quality.hpp"
#include "stopwatch.hpp"
#include "tet_mesh_report.hpp"

namespace molmesh::cli {

namespace {

struct QualityArguments {
  std::string mesh_path;
  OutputTarget output;
  int threads = 0;
};

void run(const QualityArguments& args) {
  Stopwatch clock;
  nlohmann::json timings;
  const TetMesh mesh = read_tet_msh(args.mesh_path);
  timings["read"] = clock.lap();
  const nlohmann::json volume = volume_section(mesh, args.threads).json;
  timings["quality"] = clock.lap();
  print_volume_summary(volume);
  if (!args.output.prefix.empty() || !args.output.json_path.empty())
    write_json(args.output.summary_path(), {{"mesh", args.mesh_path}, {"volume", volume}, {"timings_s", timings}});
}

}  // namespace

void register_quality_command(CLI::App& app) {
  auto args = std::make_shared<QualityArguments>();
  auto* command = app.add_subcommand("quality", "Quality report of any tetrahedral mesh (Gmsh .msh)");
  command->add_option("MESH", args->mesh_path, "Tetrahedral mesh, Gmsh .msh")->required();
  add_output_options(*command, args->output, "PREFIX.json", false);
  command->add_option("--threads", args->threads, "Worker threads (0 = all cores)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
  command->callback([args] { run(*args); });
}

}  // namespace molmesh::cli
