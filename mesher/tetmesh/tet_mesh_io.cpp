#include "mesher/tetmesh/tet_mesh_io.hpp"

#include <gmsh.h>

#include <algorithm>
#include <charconv>
#include <map>
#include <set>
#include <string>

#include "mesher/core/atomic_file.hpp"
#include "mesher/core/error.hpp"
#include "mesher/core/gmsh_session.hpp"
#include "mesher/core/mesh_ids.hpp"
#include "mesher/tetmesh/msh_reader.hpp"

namespace molmesh {

namespace {

constexpr int gmsh_triangle = 2, gmsh_tetrahedron = 4;

// Text output of large meshes: numbers through std::to_chars, in the shortest form that reads
// back to the same value, collected in a buffer written in large pieces. (An ostream at 17 digits
// spent more time on a million-tetrahedron VTU than the rest of the volume stage's output.)
class TextWriter {
 public:
  explicit TextWriter(std::ostream& out) : out_(out) { text_.reserve(flush_size + 64); }
  TextWriter(const TextWriter&) = delete;
  TextWriter& operator=(const TextWriter&) = delete;
  ~TextWriter() { flush(); }

  TextWriter& operator<<(const char* text) {
    text_ += text;
    return maybe_flush();
  }
  TextWriter& operator<<(char c) {
    text_ += c;
    return maybe_flush();
  }
  template <class Number>
  TextWriter& operator<<(Number value) {
    char digits[40];
    const auto end = std::to_chars(digits, digits + sizeof digits, value).ptr;
    text_.append(digits, end);
    return maybe_flush();
  }
  void flush() {
    out_.write(text_.data(), std::streamsize(text_.size()));
    text_.clear();
  }

 private:
  static constexpr std::size_t flush_size = std::size_t(1) << 20;
  TextWriter& maybe_flush() {
    if (text_.size() >= flush_size) flush();
    return *this;
  }
  std::ostream& out_;
  std::string text_;
};

}  // namespace

std::string region_name(int id) {
  if (id == mesh_ids::solvent) return "solvent";
  if (id == mesh_ids::molecule) return "molecule";
  return "region_" + std::to_string(id);
}

void write_tet_msh(const std::string& path, const TetMesh& mesh) {
  {
    const GmshSession session;
    gmsh::model::add("molmesh_volume");
    std::set<int> regions(mesh.tet_regions.begin(), mesh.tet_regions.end());
    std::set<int> boundaries(mesh.boundary_ids.begin(), mesh.boundary_ids.end());
    std::map<int, int> volume_entity, surface_entity;
    for (int region : regions) volume_entity[region] = gmsh::model::addDiscreteEntity(3);
    for (int id : boundaries) surface_entity[id] = gmsh::model::addDiscreteEntity(2);

    // All nodes live on the first volume entity; elements of every entity refer to them by tag.
    std::vector<std::size_t> node_tags(mesh.vertices.size());
    std::vector<double> coordinates;
    coordinates.reserve(3 * mesh.vertices.size());
    for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
      node_tags[v] = v + 1;
      coordinates.insert(coordinates.end(), {mesh.vertices[v].x(), mesh.vertices[v].y(), mesh.vertices[v].z()});
    }
    if (!regions.empty()) gmsh::model::mesh::addNodes(3, volume_entity.begin()->second, node_tags, coordinates);

    std::size_t next_element = 1;
    for (int region : regions) {
      std::vector<std::size_t> tags, nodes;
      for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
        if (mesh.tet_regions[t] != region) continue;
        tags.push_back(next_element++);
        for (int c : mesh.tets[t]) nodes.push_back(std::size_t(c) + 1);
      }
      gmsh::model::mesh::addElementsByType(volume_entity[region], gmsh_tetrahedron, tags, nodes);
      gmsh::model::addPhysicalGroup(3, {volume_entity[region]}, region);
      gmsh::model::setPhysicalName(3, region, region_name(region));
    }
    for (int id : boundaries) {
      std::vector<std::size_t> tags, nodes;
      for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f) {
        if (mesh.boundary_ids[f] != id) continue;
        tags.push_back(next_element++);
        for (int c : mesh.boundary_faces[f]) nodes.push_back(std::size_t(c) + 1);
      }
      gmsh::model::mesh::addElementsByType(surface_entity[id], gmsh_triangle, tags, nodes);
      gmsh::model::addPhysicalGroup(2, {surface_entity[id]}, id);
      gmsh::model::setPhysicalName(2, id, mesh_ids::boundary_name(id));
    }
    write_model_atomically(path);
  }
}

void write_tet_vtu(const std::string& path, const TetMesh& mesh, const std::vector<TetQuality>& given) {
  const std::vector<TetQuality> computed = given.size() == mesh.tets.size() ? std::vector<TetQuality>{} : tet_qualities(mesh);
  const std::vector<TetQuality>& qualities = given.size() == mesh.tets.size() ? given : computed;
  const std::size_t tets = mesh.tets.size(), faces = mesh.boundary_faces.size();
  write_file_atomically(path, [&](std::ostream& stream) {
    TextWriter out(stream);
    out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\">\n"
        << "  <UnstructuredGrid>\n    <Piece NumberOfPoints=\"" << mesh.vertices.size() << "\" NumberOfCells=\""
        << tets + faces << "\">\n      <Points>\n"
        << "        <DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
    for (const auto& v : mesh.vertices) out << v.x() << ' ' << v.y() << ' ' << v.z() << '\n';
    out << "        </DataArray>\n      </Points>\n      <CellData Scalars=\"region\">\n";
    auto int_field = [&](const char* name, auto tet_value, auto face_value) {
      out << "        <DataArray type=\"Int32\" Name=\"" << name << "\" format=\"ascii\">\n";
      for (std::size_t t = 0; t < tets; ++t) out << tet_value(t) << '\n';
      for (std::size_t f = 0; f < faces; ++f) out << face_value(f) << '\n';
      out << "        </DataArray>\n";
    };
    // Quality fields to a viewer's precision.
    auto real_field = [&](const char* name, auto tet_value) {
      out << "        <DataArray type=\"Float32\" Name=\"" << name << "\" format=\"ascii\">\n";
      for (std::size_t t = 0; t < tets; ++t) out << float(tet_value(t)) << '\n';
      for (std::size_t f = 0; f < faces; ++f) out << "-1\n";
      out << "        </DataArray>\n";
    };
    int_field("region", [&](std::size_t t) { return mesh.tet_regions[t]; }, [](std::size_t) { return 0; });
    int_field("boundary_id", [](std::size_t) { return 0; }, [&](std::size_t f) { return mesh.boundary_ids[f]; });
    real_field("min_dihedral_deg", [&](std::size_t t) { return qualities[t].min_dihedral_deg; });
    real_field("max_dihedral_deg", [&](std::size_t t) { return qualities[t].max_dihedral_deg; });
    real_field("joe_liu", [&](std::size_t t) { return qualities[t].joe_liu; });
    real_field("radius_ratio", [&](std::size_t t) { return qualities[t].radius_ratio; });
    out << "      </CellData>\n      <Cells>\n        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
    for (const auto& t : mesh.tets) out << t[0] << ' ' << t[1] << ' ' << t[2] << ' ' << t[3] << '\n';
    for (const auto& f : mesh.boundary_faces) out << f[0] << ' ' << f[1] << ' ' << f[2] << '\n';
    out << "        </DataArray>\n        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
    for (std::size_t t = 1; t <= tets; ++t) out << 4 * t << '\n';
    for (std::size_t f = 1; f <= faces; ++f) out << 4 * tets + 3 * f << '\n';
    out << "        </DataArray>\n        <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
    for (std::size_t t = 0; t < tets; ++t) out << "10\n";  // VTK_TETRA
    for (std::size_t f = 0; f < faces; ++f) out << "5\n";  // VTK_TRIANGLE
    out << "        </DataArray>\n      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n";
  });
}

void write_tetgen_files(const std::string& prefix, const TetMesh& mesh) {
  write_file_atomically(prefix + ".node", [&](std::ostream& stream) {
    TextWriter out(stream);
    out << "# molmesh volume mesh: vertices (numbered from 1)\n" << mesh.vertices.size() << " 3 0 0\n";
    for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
      out << v + 1 << ' ' << mesh.vertices[v].x() << ' ' << mesh.vertices[v].y() << ' ' << mesh.vertices[v].z() << '\n';
  });
  write_file_atomically(prefix + ".ele", [&](std::ostream& stream) {
    TextWriter out(stream);
    out << "# molmesh volume mesh: tetrahedra, attribute = region id (1 solvent, 2 molecule)\n"
        << mesh.tets.size() << " 4 1\n";
    for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
      const auto& tet = mesh.tets[t];
      out << t + 1 << ' ' << tet[0] + 1 << ' ' << tet[1] + 1 << ' ' << tet[2] + 1 << ' ' << tet[3] + 1 << ' '
          << mesh.tet_regions[t] << '\n';
    }
  });
  write_file_atomically(prefix + ".face", [&](std::ostream& stream) {
    TextWriter out(stream);
    out << "# molmesh volume mesh: tagged triangles, marker = boundary id (1 molecular surface, "
           "2 outer boundary, 10+i active site i)\n"
        << mesh.boundary_faces.size() << " 1\n";
    for (std::size_t f = 0; f < mesh.boundary_faces.size(); ++f) {
      const auto& face = mesh.boundary_faces[f];
      out << f + 1 << ' ' << face[0] + 1 << ' ' << face[1] + 1 << ' ' << face[2] + 1 << ' ' << mesh.boundary_ids[f] << '\n';
    }
  });
}

TetMesh read_tet_msh(const std::string& path) {
  const MshMesh file = read_msh_file(path);
  if (file.tetrahedra.empty()) throw InputError(path + ": the file holds no tetrahedra");

  // Vertices are the nodes the tetrahedra use, numbered in node tag order.
  std::map<std::size_t, int> index_of;
  for (const MshTetrahedron& tet : file.tetrahedra)
    for (const std::size_t node : tet.nodes) index_of.emplace(node, 0);
  TetMesh mesh;
  for (auto& [node, index] : index_of) {
    index = int(mesh.vertices.size());
    const std::array<double, 3>& x = file.nodes.at(node);
    mesh.vertices.emplace_back(x[0], x[1], x[2]);
  }
  for (const MshTetrahedron& tet : file.tetrahedra) {
    const std::vector<int>& physical = file.physical_tags(tet);
    mesh.tets.push_back({index_of[tet.nodes[0]], index_of[tet.nodes[1]], index_of[tet.nodes[2]], index_of[tet.nodes[3]]});
    mesh.tet_regions.push_back(physical.empty() ? 0 : physical.front());
  }
  for (const MshTriangle& triangle : file.triangles) {
    const std::vector<int>& physical = file.physical_tags(triangle);
    if (physical.empty()) continue;
    std::array<int, 3> face{};
    for (std::size_t c = 0; c < 3; ++c) {
      const auto found = index_of.find(triangle.nodes[c]);
      if (found == index_of.end()) throw InputError(path + ": a tagged triangle uses a node that no tetrahedron uses");
      face[c] = found->second;
    }
    mesh.boundary_faces.push_back(face);
    mesh.boundary_ids.push_back(physical.front());
  }
  return mesh;
}

}  // namespace molmesh
