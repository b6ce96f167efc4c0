#pragma once
// What `molmesh solve` and `molmesh run` share about rate constants: the potential a run asks for
// (APBS maps, point charges, none), and the rates' JSON section and terminal lines.

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "mesher/molecule/molecule.hpp"
#include "solver/electrostatic_potential.hpp"
#include "solver/smoluchowski_parameters.hpp"

namespace molmesh::cli {

// The charged atoms of `molecule` as point charges. Throws InputError, naming `source`, when it
// has none (a Coulomb potential would then be zero, which is never what was meant).
std::vector<PointCharge> point_charges(const Molecule& molecule, const std::string& source);

// The same for a PQR file.
std::vector<PointCharge> point_charges_of_pqr(const std::string& pqr_path);

// The potential of maps (finest first) with the charges' screened Coulomb field beyond them, or
// the charges' field alone (no maps), or none (neither). `charges` may be empty.
std::shared_ptr<const ElectrostaticPotential> build_potential(const std::vector<std::string>& maps,
                                                              const std::vector<PointCharge>& charges,
                                                              const Solvent& solvent);

// {A3_per_us, per_M_per_s, per_M_per_min} of one rate constant.
nlohmann::json rate_json(double rate_A3_per_us);

// The solve's part of a summary: rate_constant.{total, sites[], infinite_outer}, dofs, cells,
// iterations, timings_s (of the finest level), convergence[] (every level), and the solver's
// facts (outer radius, curved boundaries, ranks, dropped cavities, potential, quadrature).
nlohmann::json solve_summary(const SmoluchowskiResult& result);

// Per-level lines, per-site and total rates in every unit, and the infinite-outer-sphere rate.
void print_rates(const SmoluchowskiResult& result);

}  // namespace molmesh::cli
