#include "model_options.hpp"

#include <iostream>

#include "mesher/core/error.hpp"
#include "mesher/scale/select_c.hpp"
#include "mesher/volume/characteristic_function.hpp"
#include "mesher/volume/gaussian_density.hpp"

namespace molmesh::cli {

void add_model_options(CLI::App& command, ModelChoice& choice) {
  command.add_option("--model", choice.kind, "Volume model: gaussian (eq. 5 or 3) or characteristic (eq. 1)")
      ->capture_default_str()
      ->check(CLI::IsMember({"gaussian", "characteristic"}));
  auto* decay = command.add_option("--C", choice.decay, "Gaussian decay constant C < 0 (eq. 5)");
  auto* blobbiness = command.add_option("--B", choice.blobbiness, "Gaussian blobbiness B < 0 (eq. 3)");
  decay->excludes(blobbiness);
  command.add_option("--probe", choice.probe,
                     "Probe radius sigma in Å: inflates the characteristic function; for the "
                     "Gaussian model without --C/--B, C is chosen as C_max(sigma)");
  command.add_option("--cutoff-tolerance", choice.tolerance,
                     "Bound on the Gaussian cutoff error |G_cut - G| at any point")
      ->capture_default_str();
  command.add_option("--threads", choice.threads, "Worker threads (0 = all cores)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
}

std::unique_ptr<ImplicitModel> build_model(const Molecule& molecule, const ModelChoice& choice,
                                           nlohmann::json& report) {
  if (choice.kind == "characteristic") {
    if (choice.decay || choice.blobbiness)
      throw InputError("--C and --B apply to the gaussian model only; drop them or use --model gaussian");
    const double sigma = choice.probe.value_or(0.0);
    report = {{"kind", "characteristic"}, {"probe_A", sigma}, {"isovalue", 0.5}};
    return std::make_unique<CharacteristicFunction>(molecule, sigma);
  }

  std::unique_ptr<GaussianDensity> density;
  if (choice.blobbiness) {
    density = std::make_unique<GaussianDensity>(
        GaussianDensity::with_blobbiness(molecule, *choice.blobbiness, choice.tolerance));
    report = {{"kind", "gaussian"}, {"B", *choice.blobbiness}};
  } else {
    double decay = 0.0;
    if (choice.decay) {
      decay = *choice.decay;
      report = {{"kind", "gaussian"}, {"C", decay}};
    } else if (choice.probe) {
      SelectCOptions options;
      options.threads = choice.threads;
      options.verify = false;
      std::cerr << "choosing C for probe radius " << *choice.probe << " Å (select-c) ...\n";
      decay = select_decay_for_probe(molecule, *choice.probe, options).C_max;
      report = {{"kind", "gaussian"}, {"C", decay}, {"C_chosen_as", "C_max"}, {"probe_A", *choice.probe}};
    } else {
      throw InputError("the gaussian model needs --C, --B or --probe (to choose C for a probe radius)");
    }
    density = std::make_unique<GaussianDensity>(
        GaussianDensity::with_decay(molecule, decay, choice.tolerance));
  }
  report["isovalue"] = 1.0;
  report["cutoff"] = {{"tolerance", choice.tolerance},
                      {"error_bound", density->cutoff_error_bound()},
                      {"dropped_term_threshold", density->dropped_term_threshold()},
                      {"max_radius_A", density->max_cutoff_radius()}};
  return density;
}

}  // namespace molmesh::cli
