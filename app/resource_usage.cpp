#include "resource_usage.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <cstdio>

namespace molmesh::cli {

double peak_memory_bytes() {
  rusage self{}, children{};
  getrusage(RUSAGE_SELF, &self);
  getrusage(RUSAGE_CHILDREN, &children);
  return 1024.0 * double(std::max(self.ru_maxrss, children.ru_maxrss));
}

nlohmann::json resources_json(double wall_seconds) {
  return {{"wall_s", wall_seconds}, {"peak_memory_MB", peak_memory_bytes() / 1e6}};
}

void print_resources(double wall_seconds) {
  std::printf("time %.1f s, peak memory %.0f MB\n", wall_seconds, peak_memory_bytes() / 1e6);
}

}  // namespace molmesh::cli
