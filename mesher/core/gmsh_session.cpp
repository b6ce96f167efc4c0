#include "mesher/core/gmsh_session.hpp"

#include <gmsh.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <fstream>

#include "mesher/core/error.hpp"

namespace molmesh {

namespace {
std::mutex& gmsh_mutex() {
  static std::mutex mutex;
  return mutex;
}

// Whether the file at `path` ends with a line opening "$End": the end of its last section, where
// Gmsh finished writing it. Gmsh does not check its writes, and on a full disk (or past a file
// size limit) leaves a file cut short without a word.
bool ends_at_a_section_end(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return false;
  const std::streamoff size = in.tellg();
  const std::streamoff tail = std::min<std::streamoff>(size, 256);
  std::string text(std::size_t(tail), '\0');
  in.seekg(size - tail);
  if (!in.read(text.data(), tail) || text.empty() || text.back() != '\n') return false;
  const std::size_t previous_end = text.rfind('\n', text.size() - 2);
  return text.compare(previous_end == std::string::npos ? 0 : previous_end + 1, 4, "$End") == 0;
}

}  // namespace

GmshSession::GmshSession() : lock_(gmsh_mutex()) {
  gmsh::initialize(0, nullptr, false);
  gmsh::option::setNumber("General.Terminal", 0);
}

GmshSession::~GmshSession() { gmsh::finalize(); }

void add_gmsh_nodes(int dim, int entity, const std::vector<Eigen::Vector3d>& points) {
  std::vector<std::size_t> tags(points.size());
  std::vector<double> coordinates;
  coordinates.reserve(3 * points.size());
  for (std::size_t v = 0; v < points.size(); ++v) {
    tags[v] = v + 1;
    coordinates.insert(coordinates.end(), {points[v].x(), points[v].y(), points[v].z()});
  }
  gmsh::model::mesh::addNodes(dim, entity, tags, coordinates);
}

GmshElementBatches::GmshElementBatches(int entity, int type, std::size_t corners, std::size_t& next_element,
                                       std::size_t expected)
    : entity_(entity), type_(type), next_element_(next_element) {
  tags_.reserve(std::min(expected, gmsh_elements_per_call));
  nodes_.reserve(corners * tags_.capacity());
}

void GmshElementBatches::hand_over() {
  gmsh::model::mesh::addElementsByType(entity_, type_, tags_, nodes_);
  tags_.clear();
  nodes_.clear();
}

void write_model_atomically(const std::string& path, MshEncoding encoding) {
  const std::string temporary = path + ".tmp." + std::to_string(::getpid()) + ".msh";
  gmsh::option::setNumber("Mesh.MshFileVersion", 4.1);
  gmsh::option::setNumber("Mesh.Binary", encoding == MshEncoding::binary ? 1 : 0);
  try {
    gmsh::write(temporary);
  } catch (...) {
    std::remove(temporary.c_str());
    throw InputError("cannot write mesh file " + path + " (check that the directory exists and is writable)");
  }
  if (!ends_at_a_section_end(temporary)) {
    std::remove(temporary.c_str());
    throw InputError("failed writing output file " + path + " (disk full?)");
  }
  if (std::rename(temporary.c_str(), path.c_str()) != 0) {
    std::remove(temporary.c_str());
    throw InputError("cannot move finished output into place at " + path);
  }
}

}  // namespace molmesh
