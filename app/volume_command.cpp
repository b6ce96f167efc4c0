// molmesh volume INPUT -o PREFIX: samples a volume model on a regular grid and writes it as
// OpenDX (PREFIX.dx) and/or VTK image data (PREFIX.vti), with a JSON summary.

#include <algorithm>
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "json_output.hpp"
#include "mesher/core/error.hpp"
#include "mesher/core/memory_budget.hpp"
#include "mesher/volume/gaussian_density.hpp"
#include "mesher/volume/grid_io.hpp"
#include "model_options.hpp"
#include "stopwatch.hpp"
#include "structure_options.hpp"

namespace molmesh::cli {

namespace {

struct VolumeArguments {
  StructureInput input;
  ModelChoice model;
  OutputTarget output;
  double spacing = 0.5;
  double margin = 2.0;
  std::vector<std::string> formats{"dx", "vti"};
  bool gradient = false;
};

nlohmann::json grid_summary(const ScalarGrid& grid, double isovalue) {
  const auto [low, high] = std::minmax_element(grid.values.begin(), grid.values.end());
  const auto inside = std::count_if(grid.values.begin(), grid.values.end(),
                                    [isovalue](double v) { return v >= isovalue; });
  const double h = grid.spec.spacing;
  return {{"counts", grid.spec.counts},
          {"spacing_A", h},
          {"origin_A", {grid.spec.origin.x(), grid.spec.origin.y(), grid.spec.origin.z()}},
          {"samples", grid.spec.size()},
          {"min_value", *low},
          {"max_value", *high},
          {"samples_inside", inside},
          {"voxel_volume_inside_A3", double(inside) * h * h * h}};
}

void run(const VolumeArguments& args) {
  const bool write_gradient = args.gradient;
  Stopwatch clock;
  nlohmann::json timings;
  const Molecule molecule = args.input.read();
  timings["read"] = clock.lap();

  nlohmann::json model_report;
  const auto model = build_model(molecule, args.model, model_report);
  timings["model"] = clock.lap();

  const GridSpec spec = grid_covering(model->bounding_box(), args.spacing, args.margin);
  check_memory_budget("the volume map", (write_gradient ? 4.0 : 1.0) * grid_bytes(spec.size()),
                      std::to_string(spec.size()) + " grid points" + (write_gradient ? ", 4 fields" : ""),
                      "use a coarser --spacing (memory falls with its cube) or a smaller structure");
  std::vector<ScalarGrid> fields;
  std::vector<std::string> names{"density"};
  const auto* density = dynamic_cast<const GaussianDensity*>(model.get());
  if (write_gradient) {
    if (!density) throw InputError("--gradient needs the gaussian model (the characteristic function has no gradient)");
    auto sampled = density->sample_with_gradient(spec, args.model.threads);
    fields.assign(std::make_move_iterator(sampled.begin()), std::make_move_iterator(sampled.end()));
    names = {"density", "gradient_x", "gradient_y", "gradient_z"};
  } else {
    fields.push_back(model->sample(spec, args.model.threads));
  }
  if (!density) names.front() = "characteristic";
  timings["sample_grid"] = clock.lap();

  std::vector<std::string> written;
  for (const auto& format : args.formats) {
    if (format == "dx") {
      write_dx(args.output.prefix + ".dx", fields.front(), molecule.source + ", " + model_report.dump());
      written.push_back(args.output.prefix + ".dx");
    } else {
      std::vector<const ScalarGrid*> pointers;
      for (const auto& field : fields) pointers.push_back(&field);
      write_vti(args.output.prefix + ".vti", names, pointers);
      written.push_back(args.output.prefix + ".vti");
    }
  }
  timings["write"] = clock.lap();

  const nlohmann::json summary = {{"molecule", describe_molecule(molecule)},
                                  {"model", model_report},
                                  {"grid", grid_summary(fields.front(), model->isovalue())},
                                  {"files", written},
                                  {"timings_s", timings}};
  const std::string json_path = args.output.summary_path();
  write_json(json_path, summary);
  std::printf("%zu x %zu x %zu grid (%.3g Å) sampled in %.3f s; wrote", spec.counts[0], spec.counts[1],
              spec.counts[2], spec.spacing, double(timings["sample_grid"]));
  for (const auto& file : written) std::printf(" %s", file.c_str());
  std::printf(" %s\n", json_path.c_str());
}

}  // namespace

void register_volume_command(CLI::App& app) {
  auto args = std::make_shared<VolumeArguments>();
  auto* command = app.add_subcommand("volume", "Sample a volume model on a grid and write OpenDX / VTK image data");
  add_structure_options(*command, args->input);
  add_model_options(*command, args->model);
  add_output_options(*command, args->output, "PREFIX.dx, PREFIX.vti, PREFIX.json");
  command->add_option("--spacing", args->spacing, "Grid spacing in Å")->capture_default_str()->check(CLI::PositiveNumber);
  command->add_option("--margin", args->margin, "Extra space around the model's bounding box, Å")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  command->add_option("--formats", args->formats, "Files to write: dx and/or vti")
      ->capture_default_str()
      ->check(CLI::IsMember({"dx", "vti"}));
  command->add_flag("--gradient", args->gradient, "Also write the gradient of G (vti only)");
  command->callback([args] { run(*args); });
}

}  // namespace molmesh::cli
