// molmesh select-c INPUT --sigma S: the Gaussian decay constants C_min, C_mean and C_max that
// make e_min, e_mean and e_max of M(C) equal to the probe radius (paper section 3).

#include <cstdio>
#include <filesystem>
#include <memory>

#include "commands.hpp"
#include "json_output.hpp"
#include "mesher/scale/select_c.hpp"
#include "stopwatch.hpp"
#include "structure_options.hpp"

namespace molmesh::cli {

namespace {

struct SelectCArguments {
  StructureInput input;
  double sigma = 0.0;
  SelectCOptions options;
  OutputTarget output;
};

void print_table(const SelectCResult& result) {
  std::printf("%12s %10s %10s %10s %9s\n", "C", "e_min/Å", "e_mean/Å", "e_max/Å", "N0 points");
  for (const auto& row : result.table)
    std::printf("%12.6f %10.4f %10.4f %10.4f %9zu\n", row.decay, row.e_min, row.e_mean, row.e_max,
                row.counted_samples);
  std::printf("\nsigma = %g Å\n", result.sigma);
  std::printf("C_min  = %.6f", result.C_min);
  if (result.achieved_e_min > 0) std::printf("   (e_min there = %.4f Å)", result.achieved_e_min);
  std::printf("\nC_mean = %.6f", result.C_mean);
  if (result.achieved_e_mean > 0) std::printf("   (e_mean there = %.4f Å)", result.achieved_e_mean);
  std::printf("\nC_max  = %.6f", result.C_max);
  if (result.achieved_e_max > 0) std::printf("   (e_max there = %.4f Å)", result.achieved_e_max);
  std::printf("\n");
}

nlohmann::json summarize(const SelectCArguments& args, const Molecule& molecule,
                         const SelectCResult& result, double seconds) {
  nlohmann::json table = nlohmann::json::array();
  for (const auto& row : result.table)
    table.push_back({{"C", row.decay}, {"e_min", row.e_min}, {"e_mean", row.e_mean},
                     {"e_max", row.e_max}, {"counted_samples", row.counted_samples},
                     {"counted_area_A2", row.counted_area}, {"unresolved_rays", row.unresolved},
                     {"interpolant_spacing_A", row.grid_spacing}, {"exactly_solved_rays", row.exactly_solved},
                     {"mean_exact_correction_A", row.mean_polish_correction},
                     {"max_exact_correction_A", row.max_polish_correction}});
  nlohmann::json summary = {
      {"C_min", result.C_min},
      {"C_mean", result.C_mean},
      {"C_max", result.C_max},
      {"sigma_A", result.sigma},
      {"table", table},
      {"molecule", describe_molecule(molecule)},
      {"sampling", {{"icosphere_level", args.options.icosphere_level},
                    {"points_per_sphere", result.points_per_sphere},
                    {"sampled_points", result.sampled_points},
                    {"points_on_vdw_surface", result.surface_points}}},
      {"parameters", {{"first_C", args.options.first_decay},
                      {"cutoff_tolerance", args.options.tolerance},
                      {"threads", args.options.threads}}},
      {"timings_s", {{"select_c", seconds}}},
  };
  if (args.options.verify)
    summary["achieved"] = {{"e_min_at_C_min", result.achieved_e_min},
                           {"e_mean_at_C_mean", result.achieved_e_mean},
                           {"e_max_at_C_max", result.achieved_e_max}};
  return summary;
}

void run(const SelectCArguments& args) {
  Stopwatch clock;
  const Molecule molecule = args.input.read();
  SelectCOptions options = args.options;
  options.on_evaluation = [](const SurfaceErrorMetrics& m, double seconds) {
    std::fprintf(stderr, "  e(C = %.6f): min %.4f  mean %.4f  max %.4f Å  (%.1f s", m.decay, m.e_min,
                 m.e_mean, m.e_max, seconds);
    if (m.grid_spacing > 0)
      std::fprintf(stderr, "; on a %.3g Å interpolant, %zu rays checked exactly: mean shift %.1e Å",
                   m.grid_spacing, m.exactly_solved, m.mean_polish_correction);
    std::fprintf(stderr, ")\n");
  };
  const SelectCResult result = select_decay_for_probe(molecule, args.sigma, options);
  const double seconds = clock.lap();
  print_table(result);

  OutputTarget output = args.output;
  if (output.prefix.empty()) output.prefix = std::filesystem::path(args.input.path).stem().string() + "_select_c";
  const std::string json_path = output.summary_path();
  write_json(json_path, summarize(args, molecule, result, seconds));
  std::printf("summary written to %s (%.2f s)\n", json_path.c_str(), seconds);
}

}  // namespace

void register_select_c_command(CLI::App& app) {
  auto args = std::make_shared<SelectCArguments>();
  auto* command = app.add_subcommand(
      "select-c", "Choose the Gaussian decay constant C for a probe radius (paper section 3)");
  add_structure_options(*command, args->input);
  command->add_option("--sigma", args->sigma, "Probe radius sigma in Å")->required();
  add_output_options(*command, args->output, "PREFIX.json (default PREFIX: the input's name + _select_c)", false);
  command->add_option("--first-C", args->options.first_decay, "First C of the table C_{k+1} = 2 C_k")
      ->capture_default_str();
  command->add_option("--sphere-level", args->options.icosphere_level,
                      "Icosphere level of the atom-sphere sampling (points per atom: 12, 42, 162, 642, ...)")
      ->capture_default_str()
      ->check(CLI::Range(0, 6));
  command->add_option("--cutoff-tolerance", args->options.tolerance, "Bound on the Gaussian cutoff error")
      ->capture_default_str();
  command->add_option("--threads", args->options.threads, "Worker threads (0 = all cores)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
  command->add_flag("!--no-verify", args->options.verify, "Skip evaluating e at the chosen C values");
  command->callback([args] { run(*args); });
}

}  // namespace molmesh::cli
