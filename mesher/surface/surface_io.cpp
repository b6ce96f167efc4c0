#include "mesher/surface/surface_io.hpp"

#include <Eigen/Geometry>
#include <cstdint>
#include <cstring>
#include <iomanip>
#include <limits>
#include <map>

#include <gmsh.h>


#include "mesher/core/atomic_file.hpp"
#include "mesher/core/error.hpp"
#include "mesher/core/gmsh_session.hpp"
#include "mesher/core/mesh_ids.hpp"

namespace molmesh {

VertexLabels vertex_labels(const Molecule& molecule, const std::vector<std::size_t>& owners) {
  VertexLabels labels;
  std::map<std::string, int> chain_of;
  for (std::size_t owner : owners) {
    const Atom& atom = molecule.atoms[owner];
    labels.atom_serial.push_back(atom.serial);
    labels.residue_number.push_back(atom.residue_number);
    const auto [it, inserted] = chain_of.emplace(atom.chain, int(labels.chain_names.size()));
    if (inserted) labels.chain_names.push_back(atom.chain);
    labels.chain_index.push_back(it->second);
  }
  return labels;
}

namespace {

void full_precision(std::ostream& out) { out << std::setprecision(std::numeric_limits<double>::max_digits10); }

}  // namespace

void write_off(const std::string& path, const TriangleMesh& mesh) {
  write_file_atomically(path, [&](std::ostream& out) {
    full_precision(out);
    out << "OFF\n" << mesh.vertices.size() << ' ' << mesh.triangles.size() << " 0\n";
    for (const auto& v : mesh.vertices) out << v.x() << ' ' << v.y() << ' ' << v.z() << '\n';
    for (const auto& t : mesh.triangles) out << "3 " << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
  });
}

void write_ply(const std::string& path, const TriangleMesh& mesh, const VertexLabels* labels) {
  write_file_atomically(path, [&](std::ostream& out) {
    full_precision(out);
    out << "ply\nformat ascii 1.0\ncomment molmesh molecular surface\n";
    if (labels)
      for (std::size_t c = 0; c < labels->chain_names.size(); ++c)
        out << "comment chain " << c << " = '" << labels->chain_names[c] << "'\n";
    out << "element vertex " << mesh.vertices.size() << "\nproperty double x\nproperty double y\nproperty double z\n";
    if (labels) out << "property int atom\nproperty int residue\nproperty int chain\n";
    out << "element face " << mesh.triangles.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
    for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
      const auto& p = mesh.vertices[v];
      out << p.x() << ' ' << p.y() << ' ' << p.z();
      if (labels)
        out << ' ' << labels->atom_serial[v] << ' ' << labels->residue_number[v] << ' ' << labels->chain_index[v];
      out << '\n';
    }
    for (const auto& t : mesh.triangles) out << "3 " << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
  });
}

void write_stl(const std::string& path, const TriangleMesh& mesh) {
  write_file_atomically(path, [&](std::ostream& out) {
    char header[80] = {};
    std::strncpy(header, "molmesh molecular surface", sizeof header - 1);
    out.write(header, sizeof header);
    const auto count = static_cast<std::uint32_t>(mesh.triangles.size());
    out.write(reinterpret_cast<const char*>(&count), 4);
    for (const auto& t : mesh.triangles) {
      const auto &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]], &c = mesh.vertices[t[2]];
      const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
      float record[12];
      for (int k = 0; k < 3; ++k) {
        record[k] = float(n[k]);
        record[3 + k] = float(a[k]);
        record[6 + k] = float(b[k]);
        record[9 + k] = float(c[k]);
      }
      out.write(reinterpret_cast<const char*>(record), sizeof record);
      const std::uint16_t attributes = 0;
      out.write(reinterpret_cast<const char*>(&attributes), 2);
    }
  });
}

void write_vtu(const std::string& path, const TriangleMesh& mesh, const VertexLabels* labels) {
  write_file_atomically(path, [&](std::ostream& out) {
    full_precision(out);
    out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\">\n"
        << "  <UnstructuredGrid>\n    <Piece NumberOfPoints=\"" << mesh.vertices.size() << "\" NumberOfCells=\""
        << mesh.triangles.size() << "\">\n      <Points>\n"
        << "        <DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
    for (const auto& v : mesh.vertices) out << v.x() << ' ' << v.y() << ' ' << v.z() << '\n';
    out << "        </DataArray>\n      </Points>\n";
    if (labels) {
      out << "      <PointData Scalars=\"chain\">\n";
      auto field = [&](const char* name, const std::vector<int>& values) {
        out << "        <DataArray type=\"Int32\" Name=\"" << name << "\" format=\"ascii\">\n";
        for (int v : values) out << v << '\n';
        out << "        </DataArray>\n";
      };
      field("atom", labels->atom_serial);
      field("residue", labels->residue_number);
      field("chain", labels->chain_index);
      out << "      </PointData>\n";
    }
    out << "      <Cells>\n        <DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">\n";
    for (const auto& t : mesh.triangles) out << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
    out << "        </DataArray>\n        <DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">\n";
    for (std::size_t f = 1; f <= mesh.triangles.size(); ++f) out << 3 * f << '\n';
    out << "        </DataArray>\n        <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f) out << "5\n";  // VTK_TRIANGLE
    out << "        </DataArray>\n      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n";
  });
}

void write_surface_msh(const std::string& path, const TriangleMesh& mesh) {
  {
    const GmshSession session;
    gmsh::model::add("molecular_surface");
    const int surface = gmsh::model::addDiscreteEntity(2);
    add_gmsh_nodes(2, surface, mesh.vertices);
    constexpr int gmsh_triangle = 2;
    std::size_t next_element = 1;
    add_gmsh_elements(surface, gmsh_triangle, mesh.triangles, [](std::size_t) { return true; }, next_element);
    gmsh::model::addPhysicalGroup(2, {surface}, mesh_ids::molecular_surface);
    gmsh::model::setPhysicalName(2, mesh_ids::molecular_surface, mesh_ids::boundary_name(mesh_ids::molecular_surface));
    write_model_atomically(path);
  }
}

}  // namespace molmesh
