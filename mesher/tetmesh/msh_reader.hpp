#pragma once
// Reading Gmsh MSH 4.1 files, ASCII or binary (what molmesh mesh and gmsh -format msh41 write):
// the nodes, and the triangles and tetrahedra with the physical tags of the entities they belong
// to.
//
// molmesh reads these files itself instead of through the Gmsh SDK, because Gmsh trusts the
// counts, tags and references in a file and crashes (or parses it as a .geo script, which can
// run commands) when they are wrong. Every count, tag, reference and number is checked here,
// and every problem is an InputError naming the file and line.

#include <array>
#include <cstddef>
#include <string>
#include <unordered_map>
#include <vector>

namespace molmesh {

struct MshTriangle {
  std::array<std::size_t, 3> nodes;  // node tags of the corners
  std::size_t entity;                // index into MshMesh::physical_tags_of_entity
};

struct MshTetrahedron {
  std::array<std::size_t, 4> nodes;
  std::size_t entity;
};

struct MshMesh {
  std::unordered_map<std::size_t, std::array<double, 3>> nodes;  // by node tag
  std::vector<std::vector<int>> physical_tags_of_entity;         // in file order; may be empty
  // First-order elements, and the corners of second-order ones; other element types are
  // checked and skipped.
  std::vector<MshTriangle> triangles;
  std::vector<MshTetrahedron> tetrahedra;

  template <typename Element>
  const std::vector<int>& physical_tags(const Element& element) const {
    return physical_tags_of_entity[element.entity];
  }
};

// Reads `path` (plain or gzipped). Throws InputError naming the file, and the line where one is
// (in a binary file's data, the byte) at fault, for anything but a well-formed MSH 4.1 file whose
// elements use defined nodes. A binary file must use this machine's byte order and 8-byte counts,
// as Gmsh writes them on it.
MshMesh read_msh_file(const std::string& path);

}  // namespace molmesh
