#pragma once
// Command-line options shared by every subcommand that reads a structure.

#include <CLI/CLI.hpp>
#include <string>

#include "mesher/molecule/read_structure.hpp"

namespace molmesh::cli {

struct StructureInput {
  std::string path;
  std::string format = "auto";
  ReadOptions options;
  std::string coarse_grain = "atoms";  // --coarse-grain: atoms | residues | residues:N

  // Reads the structure with the options given on the command line, as beads where asked.
  Molecule read() const;
};

// Adds the positional INPUT and the --format/--model/--drop-*/--chains/--coarse-grain options.
void add_structure_options(CLI::App& command, StructureInput& input);

}  // namespace molmesh::cli
