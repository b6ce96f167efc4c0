#include "rate_report.hpp"

#include <cstdio>

#include "mesher/core/error.hpp"
#include "mesher/molecule/read_structure.hpp"

namespace molmesh::cli {

std::vector<PointCharge> point_charges(const Molecule& molecule, const std::string& source) {
  std::vector<PointCharge> charges;
  for (const Atom& atom : molecule.atoms)
    if (atom.charge != 0.0) charges.push_back({atom.position, atom.charge});
  if (charges.empty()) throw InputError(source + " holds no charged atom; the Coulomb potential would be zero");
  return charges;
}

std::vector<PointCharge> point_charges_of_pqr(const std::string& pqr_path) {
  ReadOptions options;
  options.format = StructureFormat::pqr;
  return point_charges(read_structure(pqr_path, options), pqr_path);
}

std::shared_ptr<const ElectrostaticPotential> build_potential(const std::vector<std::string>& maps,
                                                              const std::vector<PointCharge>& charges,
                                                              const Solvent& solvent) {
  std::shared_ptr<const ElectrostaticPotential> coulomb;
  if (!charges.empty()) coulomb = std::make_shared<ScreenedCoulombPotential>(charges, solvent);
  if (!maps.empty()) return std::make_shared<GridPotential>(GridPotential::read(maps, coulomb));
  if (coulomb) return coulomb;
  return std::make_shared<ZeroPotential>();
}

nlohmann::json rate_json(double rate_A3_per_us) {
  return {{"A3_per_us", rate_A3_per_us},
          {"per_M_per_s", per_molar_per_second(rate_A3_per_us)},
          {"per_M_per_min", per_molar_per_minute(rate_A3_per_us)}};
}

nlohmann::json solve_summary(const SmoluchowskiResult& result) {
  const RateLevel& finest = result.levels.back();
  nlohmann::json sites = nlohmann::json::array();
  for (const SiteRate& site : finest.sites) {
    nlohmann::json entry = rate_json(site.rate_A3_per_us);
    entry["name"] = site.name;
    entry["boundary_id"] = site.boundary_id;
    entry["absorbing"] = site.absorbing;
    entry["area_A2"] = site.area_A2;
    entry["sealed_faces"] = site.sealed_faces;
    sites.push_back(entry);
  }
  nlohmann::json levels = nlohmann::json::array();
  for (const RateLevel& level : result.levels)
    levels.push_back({{"level", level.level},
                      {"cells", level.cells},
                      {"dofs", level.dofs},
                      {"iterations", level.iterations},
                      {"total_A3_per_us", level.total_A3_per_us},
                      {"infinite_outer_A3_per_us", level.infinite_outer_A3_per_us},
                      {"timings_s", level.timings_s}});
  return {{"rate_constant",
           {{"total", rate_json(finest.total_A3_per_us)},
            {"sites", sites},
            {"infinite_outer", rate_json(finest.infinite_outer_A3_per_us)}}},
          {"dofs", finest.dofs},
          {"cells", finest.cells},
          {"iterations", finest.iterations},
          {"timings_s", finest.timings_s},
          {"convergence", levels},
          {"outer_radius_A", result.outer_radius_A},
          {"outer_boundary_is_sphere", result.outer_boundary_is_sphere},
          {"curved_boundaries", result.curved_boundaries},
          {"mpi_ranks", result.mpi_ranks},
          {"dropped_cavity_tetrahedra", result.dropped_cavity_tetrahedra},
          {"potential", result.potential},
          {"quadrature", {{"rule", result.quadrature_note}, {"composite_cells", result.refined_quadrature_cells}}}};
}

void print_rates(const SmoluchowskiResult& result) {
  for (const RateLevel& level : result.levels)
    std::printf("level %u: %zu cells, %zu dofs, %u CG iterations: k = %.6g A^3/us\n", level.level, level.cells,
                level.dofs, level.iterations, level.total_A3_per_us);
  const RateLevel& finest = result.levels.back();
  for (const SiteRate& site : finest.sites)
    std::printf("  %-16s k = %.6g A^3/us = %.4g M^-1 s^-1 = %.4g M^-1 min^-1 (%s, %.4g A^2)\n", site.name.c_str(),
                site.rate_A3_per_us, per_molar_per_second(site.rate_A3_per_us),
                per_molar_per_minute(site.rate_A3_per_us), site.absorbing ? "absorbing" : "partially reactive",
                site.area_A2);
  for (const SiteRate& site : finest.sites)
    if (site.sealed_faces > 0)
      std::printf("note: %zu faces of %s lie in solvent pockets sealed off from the bulk, which no ligand reaches%s; "
                  "a surface with a smaller probe (a more negative C) or a finer spacing may open them\n",
                  site.sealed_faces, site.name.c_str(),
                  site.area_A2 > 0.0 ? "" : " (all of it: the site is blocked, k = 0)");
  std::printf("total k = %.6g A^3/us = %.4g M^-1 s^-1 = %.4g M^-1 min^-1\n", finest.total_A3_per_us,
              per_molar_per_second(finest.total_A3_per_us), per_molar_per_minute(finest.total_A3_per_us));
  std::printf("outer sphere b = %.4g A; k for b -> infinity: %.6g A^3/us = %.4g M^-1 min^-1\n", result.outer_radius_A,
              finest.infinite_outer_A3_per_us, per_molar_per_minute(finest.infinite_outer_A3_per_us));
}

}  // namespace molmesh::cli
