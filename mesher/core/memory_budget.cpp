#include "mesher/core/memory_budget.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "mesher/core/error.hpp"

namespace molmesh {

namespace {

std::string gigabytes(double bytes) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g GB", bytes / 1e9);
  return text;
}

// MemAvailable from /proc/meminfo, bytes; 0 if it cannot be read.
double meminfo_available() {
  std::ifstream meminfo("/proc/meminfo");
  std::string line;
  while (std::getline(meminfo, line)) {
    std::istringstream fields(line);
    std::string key;
    double kilobytes = 0.0;
    if (fields >> key >> kilobytes && key == "MemAvailable:") return 1024.0 * kilobytes;
  }
  return 0.0;
}

}  // namespace

double available_memory_bytes() {
  if (const char* limit = std::getenv("MOLMESH_MEMORY_LIMIT_GB")) {
    char* end = nullptr;
    const double gb = std::strtod(limit, &end);
    if (end == limit || *end != '\0' || !(gb > 0.0))
      throw InputError(std::string("MOLMESH_MEMORY_LIMIT_GB must be a positive number of GB, got '") + limit + "'");
    return gb * 1e9;
  }
  const double available = meminfo_available();
  if (available > 0.0) return available;
  return double(sysconf(_SC_AVPHYS_PAGES)) * double(sysconf(_SC_PAGESIZE));
}

void check_memory_budget(const std::string& what, double estimated_bytes, const std::string& basis,
                         const std::string& fix) {
  const double available = available_memory_bytes();
  if (estimated_bytes <= available) return;
  throw InputError(what + " needs about " + gigabytes(estimated_bytes) + " (" + basis + "), but only " +
                   gigabytes(available) + " are available; " + fix);
}

double grid_bytes(std::size_t points) { return 9.0 * double(points); }

double surface_bytes(std::size_t crossing_edges) { return 60e6 + 1150.0 * double(crossing_edges); }

double narrow_band_values_bytes(std::size_t points) { return 4.0 * double(points); }

double label_repair_bytes(std::size_t points) { return 2.0 * double(points); }

double estimated_tetrahedra(std::size_t surface_vertices, bool mesh_interior) {
  return (mesh_interior ? 21.5 : 10.5) * double(surface_vertices);
}

double tetrahedra_for_volume_bound(double meshed_volume, double max_volume) {
  return 6.0 * meshed_volume / max_volume;
}

double volume_mesh_bytes(double tetrahedra) { return 500.0 * tetrahedra; }

double estimated_octree_tetrahedra(const OctreeMeshExtent& extent) {
  const double sphere_in_outer_cells = 4.0 * M_PI * std::pow(extent.outer_radius / extent.outer_edge, 2);
  double refined = 0.0;
  for (const double radius : extent.refinement_radii) {
    const double r = radius / extent.finest_edge;
    refined += 73.0 * 4.0 * M_PI * r * r + 1.6 * 4.0 / 3.0 * M_PI * r * r * r;
  }
  return (extent.mesh_interior ? 35.7 : 19.3) * double(extent.crossing_edges) + 30.0 * sphere_in_outer_cells +
         3.0 * 2.5 * sphere_in_outer_cells * double(extent.extension_layers) + refined;
}

namespace {
constexpr double program_bytes = 60e6;
}

double octree_extraction_bytes(double tetrahedra) { return program_bytes + 125.0 * tetrahedra; }

double octree_volume_mesh_bytes(double tetrahedra) { return program_bytes + 170.0 * tetrahedra; }

double octree_low_memory_mesh_bytes(double tetrahedra) { return program_bytes + 127.0 * tetrahedra; }

}  // namespace molmesh
