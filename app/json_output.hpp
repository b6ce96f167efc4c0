#pragma once
// JSON summaries: every subcommand writes one (PREFIX.json or --json FILE), atomically.

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <string>

#include "mesher/molecule/molecule.hpp"

namespace molmesh::cli {

void write_json(const std::string& path, const nlohmann::json& summary);

// Where a subcommand writes: files PREFIX.<ext>, and its summary PREFIX.json or --json FILE.
struct OutputTarget {
  std::string prefix;
  std::string json_path;
  std::string summary_path() const { return json_path.empty() ? prefix + ".json" : json_path; }
};

// Adds -o/--output PREFIX (required unless `prefix_required` is false) and --json FILE;
// `files` says what is written, e.g. "PREFIX.dx, PREFIX.vti, PREFIX.json".
void add_output_options(CLI::App& command, OutputTarget& target, const std::string& files,
                        bool prefix_required = true);

// What a summary says about its input structure.
nlohmann::json describe_molecule(const Molecule& molecule);

}  // namespace molmesh::cli
