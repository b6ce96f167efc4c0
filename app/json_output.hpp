#pragma once
// JSON summaries: every subcommand writes one (PREFIX.json or --json FILE), atomically.

#include <nlohmann/json.hpp>
#include <string>

#include "mesher/molecule/molecule.hpp"

namespace molmesh::cli {

void write_json(const std::string& path, const nlohmann::json& summary);

// What a summary says about its input structure.
nlohmann::json describe_molecule(const Molecule& molecule);

}  // namespace molmesh::cli
