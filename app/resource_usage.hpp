#pragma once
// What a command cost: its wall-clock time and the peak resident memory, for the summary a
// user reads and the JSON a script checks against a budget.

#include <nlohmann/json.hpp>

namespace molmesh::cli {

// Peak resident memory of this process and of its finished children (TetGen runs in one), bytes.
double peak_memory_bytes();

// {"wall_s": wall_seconds, "peak_memory_MB": peak_memory_bytes() / 1e6}.
nlohmann::json resources_json(double wall_seconds);

// Prints "time T s, peak memory M MB" as the command's last line.
void print_resources(double wall_seconds);

}  // namespace molmesh::cli
