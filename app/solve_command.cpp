// molmesh solve MESH.msh -o PREFIX: diffusion-influenced rate constants from the steady-state
// Smoluchowski equation on the solvent region of a tagged mesh. Runs on one process or under
// mpirun; rank 0 prints and writes the summary.

#include <cmath>
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "json_output.hpp"
#include "mesher/core/error.hpp"
#include "mesher/core/mesh_ids.hpp"
#include "rate_report.hpp"
#include "solver_loader.hpp"

namespace molmesh::cli {

namespace {

struct SolveArguments {
  std::string mesh_path;
  OutputTarget output;
  SmoluchowskiParameters parameters;
  Solvent solvent;
  std::vector<std::string> potential_maps;
  std::string pqr_path;
  std::vector<std::string> reactivities;  // SITE=KAPPA
  std::string outer_condition = "bulk";
  bool fields = true;
};

// "active_site_3" or "13" → 13.
int reactive_patch_id(const std::string& site) {
  const std::string prefix = "active_site_";
  try {
    std::size_t used = 0;
    if (site.rfind(prefix, 0) == 0) {
      const int i = std::stoi(site.substr(prefix.size()), &used);
      if (used == site.size() - prefix.size() && i >= 0) return mesh_ids::first_active_site + i;
    } else {
      const int id = std::stoi(site, &used);
      if (used == site.size()) return id;
    }
  } catch (const std::exception&) {
  }
  throw InputError("--reactivity: '" + site + "' is not a reactive patch; write active_site_I or its boundary id 10+I");
}

std::map<int, double> parse_reactivities(const std::vector<std::string>& specs) {
  std::map<int, double> reactivity;
  for (const std::string& spec : specs) {
    const auto equals = spec.find('=');
    if (equals == std::string::npos)
      throw InputError("--reactivity '" + spec + "': write SITE=KAPPA, e.g. active_site_0=1e4 (KAPPA in A/us)");
    double kappa = NAN;
    try {
      std::size_t used = 0;
      kappa = std::stod(spec.substr(equals + 1), &used);
      if (used != spec.size() - equals - 1) kappa = NAN;
    } catch (const std::exception&) {
    }
    if (!std::isfinite(kappa)) throw InputError("--reactivity '" + spec + "': KAPPA is not a number");
    reactivity[reactive_patch_id(spec.substr(0, equals))] = kappa;
  }
  return reactivity;
}

// The potential the options ask for: maps (with the PQR charges' field beyond them), the PQR
// charges' analytic field, or none.
std::shared_ptr<const ElectrostaticPotential> build_potential(const SolveArguments& args) {
  std::vector<PointCharge> charges;
  if (!args.pqr_path.empty()) charges = point_charges_of_pqr(args.pqr_path);
  return cli::build_potential(args.potential_maps, charges, args.solvent);
}

nlohmann::json summary_of(const SolveArguments& args, const SmoluchowskiResult& result) {
  nlohmann::json reactivity = nlohmann::json::object();
  for (const auto& [id, kappa] : args.parameters.reactivity_A_per_us) reactivity[mesh_ids::boundary_name(id)] = kappa;
  const SmoluchowskiParameters& p = args.parameters;
  nlohmann::json summary = solve_summary(result);
  summary["mesh"] = args.mesh_path;
  summary["parameters"] = {{"diffusion_A2_per_us", p.diffusion_A2_per_us},
                           {"ligand_charge_e", p.ligand_charge},
                           {"temperature_K", args.solvent.temperature_K},
                           {"dielectric", args.solvent.dielectric},
                           {"ionic_strength_M", args.solvent.ionic_strength_M},
                           {"degree", p.degree},
                           {"outer_condition", args.outer_condition},
                           {"reactivity_A_per_us", reactivity},
                           {"refinements", p.refinements},
                           {"relative_tolerance", p.relative_tolerance},
                           {"potential_maps", args.potential_maps},
                           {"pqr", args.pqr_path}};
  return summary;
}

void run(SolveArguments& args) {
  const SolverMpi mpi;
  check_solvent(args.solvent);
  args.parameters.reactivity_A_per_us = parse_reactivities(args.reactivities);
  args.parameters.outer_condition = args.outer_condition == "robin" ? OuterBoundaryCondition::asymptotic_robin
                                                                    : OuterBoundaryCondition::bulk_density;
  if (args.fields) args.parameters.output_prefix = args.output.prefix;
  const auto potential = build_potential(args);
  const SmoluchowskiResult result = solver().solve_smoluchowski(args.mesh_path, *potential, args.parameters);
  if (SolverMpi::rank() != 0) return;
  write_json(args.output.summary_path(), summary_of(args, result));
  print_rates(result);
  std::printf("wrote %s%s\n", args.output.summary_path().c_str(),
              args.fields ? (" and " + args.output.prefix + (result.mpi_ranks > 1 ? ".pvtu" : ".vtu")).c_str() : "");
}

}  // namespace

void register_solve_command(CLI::App& app) {
  auto args = std::make_shared<SolveArguments>();
  auto* command = app.add_subcommand(
      "solve", "Rate constants from the steady-state Smoluchowski equation on a tagged mesh (mpirun for MPI)");
  command->add_option("MESH", args->mesh_path, "Gmsh .msh with molmesh's ids (molmesh mesh writes one)")
      ->required()
      ->check(CLI::ExistingFile);
  add_output_options(*command, args->output, "PREFIX.json and PREFIX.vtu (PREFIX.pvtu under MPI)");
  SmoluchowskiParameters& p = args->parameters;
  p.ligand_charge = 1.0;
  command->add_option("--diffusion", p.diffusion_A2_per_us, "Relative diffusion coefficient D, A^2/us")
      ->capture_default_str();
  command->add_option("--ligand-charge", p.ligand_charge, "Ligand charge z, e (W = z phi)")->capture_default_str();
  command->add_option("--temperature", args->solvent.temperature_K, "Temperature, K (for --pqr potentials)")
      ->capture_default_str();
  command->add_option("--dielectric", args->solvent.dielectric, "Solvent dielectric constant (for --pqr potentials)")
      ->capture_default_str();
  command->add_option("--degree", p.degree, "Finite-element degree")->capture_default_str()->check(CLI::IsMember({1, 2}));
  command->add_option("--potential", args->potential_maps,
                      "APBS OpenDX potential map in kT/e; repeat for focusing, finest first")
      ->check(CLI::ExistingFile);
  command->add_option("--pqr", args->pqr_path,
                      "PQR charges: the analytic Coulomb/Debye-Hueckel potential, or the far field beyond --potential maps")
      ->check(CLI::ExistingFile);
  command->add_option("--ionic-strength", args->solvent.ionic_strength_M, "Ionic strength for --pqr potentials, mol/L")
      ->capture_default_str();
  command->add_option("--reactivity", args->reactivities,
                      "SITE=KAPPA: make a patch partially reactive with rate KAPPA (A/us), e.g. active_site_0=1e4");
  command->add_option("--outer-condition", args->outer_condition,
                      "bulk: p = p_bulk on the outer boundary; robin: the asymptotic condition for an unbounded solvent")
      ->capture_default_str()
      ->check(CLI::IsMember({"bulk", "robin"}));
  command->add_option("--refinements", p.refinements, "Uniform refinements: rates at each level (convergence)")
      ->capture_default_str();
  command->add_option("--tolerance", p.relative_tolerance, "CG tolerance relative to the right-hand side")
      ->capture_default_str();
  command->add_flag("!--no-fields", args->fields, "Do not write the VTU fields");
  command->callback([args] { run(*args); });
}

}  // namespace molmesh::cli
