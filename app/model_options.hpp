#pragma once
// Command-line choice of the implicit solvation volume model, shared by every subcommand that
// builds one (volume now; surface and mesh later).

#include <CLI/CLI.hpp>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "mesher/molecule/molecule.hpp"
#include "mesher/volume/implicit_model.hpp"

namespace molmesh::cli {

struct ModelChoice {
  std::string kind = "gaussian";  // gaussian | characteristic
  std::optional<double> decay;       // --C
  std::optional<double> blobbiness;  // --B
  std::optional<double> probe;       // --probe: sigma of eq. 1, or the sigma C is chosen for
  double tolerance = 1e-6;           // Gaussian cutoff error bound
  int threads = 0;
};

void add_model_options(CLI::App& command, ModelChoice& choice);

// Builds the chosen model. For the Gaussian model given only --probe, C is chosen as C_max for
// that probe radius (paper section 3: the largest C whose surface stays inside the inflated
// molecule, which keeps cavities). What was built goes into `report`.
std::unique_ptr<ImplicitModel> build_model(const Molecule& molecule, const ModelChoice& choice,
                                           nlohmann::json& report);

}  // namespace molmesh::cli
