#include "json_output.hpp"

#include <cmath>

#include "mesher/core/atomic_file.hpp"
#include "mesher/molecule/molecule.hpp"

namespace molmesh::cli {

void write_json(const std::string& path, const nlohmann::json& summary) {
  write_file_atomically(path, [&](std::ostream& out) { out << summary.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << '\n'; });
}

void add_output_options(CLI::App& command, OutputTarget& target, const std::string& files,
                        bool prefix_required) {
  auto* prefix = command.add_option("-o,--output", target.prefix, "Output prefix; writes " + files);
  if (prefix_required) prefix->required();
  command.add_option("--json", target.json_path, "Write the JSON summary to this file instead of PREFIX.json");
}

nlohmann::json describe_molecule(const Molecule& molecule) {
  std::size_t without_volume = 0;
  double charge = 0.0;
  for (const Atom& atom : molecule.atoms) {
    if (atom.radius <= 0.0) ++without_volume;
    charge += atom.charge;
  }
  nlohmann::json description = {
      {"file", molecule.source},
      {"atoms", molecule.atoms.size()},
      {"atoms_without_volume", without_volume},
      {"radii", molecule.radii_source},
  };
  if (molecule.has_charges) description["net_charge_e"] = std::round(charge * 1e4) / 1e4;
  return description;
}

}  // namespace molmesh::cli
