#include "mesher/tetmesh/tet_mesh_io.hpp"

#include <gmsh.h>

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <stdexcept>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <unordered_map>

#include "mesher/core/atomic_file.hpp"
#include "mesher/core/error.hpp"
#include "mesher/core/gmsh_session.hpp"
#include "mesher/core/mesh_ids.hpp"
#include "mesher/core/sort_unique.hpp"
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

namespace {

// Visits the tetrahedra of a mesh a run at a time, in order: visit(tets, regions, count), for
// the .msh writer, which goes over them once per region.
using TetRunVisitor = std::function<void(const std::array<int, 4>*, const int*, std::size_t)>;
using TetRuns = std::function<void(const TetRunVisitor&)>;

// The .msh of a mesh whose `tetrahedra` tetrahedra `runs` gives, with the region ids `regions`
// among them: one discrete volume per region and one discrete surface per boundary id, each a
// physical group.
void write_msh_from_runs(const std::string& path, const std::vector<Eigen::Vector3d>& vertices,
                         const std::set<int>& regions, std::size_t tetrahedra, const TetRuns& runs,
                         const std::vector<std::array<int, 3>>& boundary_faces, const std::vector<int>& boundary_ids,
                         MshEncoding encoding) {
  const GmshSession session;
  gmsh::model::add("molmesh_volume");
  std::set<int> boundaries(boundary_ids.begin(), boundary_ids.end());
  std::map<int, int> volume_entity, surface_entity;
  for (int region : regions) volume_entity[region] = gmsh::model::addDiscreteEntity(3);
  for (int id : boundaries) surface_entity[id] = gmsh::model::addDiscreteEntity(2);

  // All nodes live on the first volume entity; elements of every entity refer to them by tag.
  if (!regions.empty()) add_gmsh_nodes(3, volume_entity.begin()->second, vertices);

  std::size_t next_element = 1;
  for (int region : regions) {
    GmshElementBatches batches(volume_entity[region], gmsh_tetrahedron, 4, next_element, tetrahedra);
    runs([&](const std::array<int, 4>* tets, const int* tet_regions, std::size_t count) {
      for (std::size_t t = 0; t < count; ++t)
        if (tet_regions[t] == region) batches.add(tets[t]);
    });
    batches.finish();
    gmsh::model::addPhysicalGroup(3, {volume_entity[region]}, region);
    gmsh::model::setPhysicalName(3, region, region_name(region));
  }
  for (int id : boundaries) {
    add_gmsh_elements(surface_entity[id], gmsh_triangle, boundary_faces,
                      [&](std::size_t f) { return boundary_ids[f] == id; }, next_element);
    gmsh::model::addPhysicalGroup(2, {surface_entity[id]}, id);
    gmsh::model::setPhysicalName(2, id, mesh_ids::boundary_name(id));
  }
  write_model_atomically(path, encoding);
}

// A tetrahedron as the scratch file holds it: its corners, then its region.
using SpilledTet = std::array<int, 5>;

// The mesh's tetrahedra moved to a scratch file for as long as this lives, and back into the
// mesh when it ends (then the file goes). The file is read back in runs, so the tetrahedra are
// never in memory twice.
class SpilledTets {
 public:
  SpilledTets(TetMesh& mesh, std::string path) : mesh_(mesh), path_(std::move(path)), count_(mesh.tets.size()) {
    file_ = std::fopen(path_.c_str(), "w+b");
    if (!file_) throw InputError("cannot create the scratch file " + path_ + " (check that its directory is writable)");
    try {
      write_all();
    } catch (...) {
      close_and_remove();  // the mesh is still whole
      throw;
    }
    std::vector<std::array<int, 4>>().swap(mesh.tets);
    std::vector<int>().swap(mesh.tet_regions);
  }
  SpilledTets(const SpilledTets&) = delete;
  SpilledTets& operator=(const SpilledTets&) = delete;
  // Removes the file; the tetrahedra come back first unless restore() brought them already.
  ~SpilledTets() {
    if (!restored_) try {
        restore();
      } catch (...) {
        // Only on a failing disk; the error that ended the writing is already on its way.
      }
    close_and_remove();
  }

  // Puts the tetrahedra back into the mesh. Throws std::runtime_error if the file comes back
  // short, which only a failing disk does.
  void restore() {
    restored_ = true;
    mesh_.tets.resize(count_);
    mesh_.tet_regions.resize(count_);
    std::size_t next = 0;
    read_runs([&](const std::array<int, 4>* tets, const int* regions, std::size_t count) {
      std::copy(tets, tets + count, mesh_.tets.begin() + std::ptrdiff_t(next));
      std::copy(regions, regions + count, mesh_.tet_regions.begin() + std::ptrdiff_t(next));
      next += count;
    });
  }

  // Calls visit on the spilled tetrahedra, a run at a time, in order.
  void read_runs(const TetRunVisitor& visit) const {
    std::rewind(file_);
    std::vector<SpilledTet> run(run_size);
    std::vector<std::array<int, 4>> tets;
    std::vector<int> regions;
    for (std::size_t begin = 0; begin < count_; begin += run_size) {
      const std::size_t count = std::min(run_size, count_ - begin);
      if (std::fread(run.data(), sizeof(SpilledTet), count, file_) != count)
        throw std::runtime_error("the scratch file " + path_ + " came back short (a failing disk?)");
      tets.resize(count);
      regions.resize(count);
      for (std::size_t t = 0; t < count; ++t) {
        tets[t] = {run[t][0], run[t][1], run[t][2], run[t][3]};
        regions[t] = run[t][4];
      }
      visit(tets.data(), regions.data(), count);
    }
  }

 private:
  static constexpr std::size_t run_size = std::size_t(1) << 16;
  void write_all() {
    std::vector<SpilledTet> run;
    for (std::size_t begin = 0; begin < count_; begin += run_size) {
      run.clear();
      for (std::size_t t = begin; t < std::min(count_, begin + run_size); ++t) {
        const auto& c = mesh_.tets[t];
        run.push_back({c[0], c[1], c[2], c[3], mesh_.tet_regions[t]});
      }
      if (std::fwrite(run.data(), sizeof(SpilledTet), run.size(), file_) != run.size())
        throw InputError("failed writing the scratch file " + path_ + " (disk full?)");
    }
    if (std::fflush(file_) != 0) throw InputError("failed writing the scratch file " + path_ + " (disk full?)");
  }
  void close_and_remove() {
    if (file_) std::fclose(file_);
    file_ = nullptr;
    std::remove(path_.c_str());
  }
  TetMesh& mesh_;
  std::string path_;
  std::size_t count_;
  std::FILE* file_ = nullptr;
  bool restored_ = false;
};

}  // namespace

void write_tet_msh(const std::string& path, const TetMesh& mesh, MshEncoding encoding) {
  const std::set<int> regions(mesh.tet_regions.begin(), mesh.tet_regions.end());
  write_msh_from_runs(path, mesh.vertices, regions, mesh.tets.size(),
                      [&mesh](const TetRunVisitor& visit) { visit(mesh.tets.data(), mesh.tet_regions.data(), mesh.tets.size()); },
                      mesh.boundary_faces, mesh.boundary_ids, encoding);
}

void write_tet_msh_spilling(const std::string& path, TetMesh& mesh, MshEncoding encoding) {
  const std::set<int> regions(mesh.tet_regions.begin(), mesh.tet_regions.end());
  const std::size_t tetrahedra = mesh.tets.size();
  SpilledTets spilled(mesh, path + ".tetrahedra");
  write_msh_from_runs(path, mesh.vertices, regions, tetrahedra, [&spilled](const TetRunVisitor& visit) { spilled.read_runs(visit); },
                      mesh.boundary_faces, mesh.boundary_ids, encoding);
  spilled.restore();
}

namespace {

// VTK's name of an array element type.
template <typename T> constexpr const char* vtk_type_name();
template <> constexpr const char* vtk_type_name<double>() { return "Float64"; }
template <> constexpr const char* vtk_type_name<float>() { return "Float32"; }
template <> constexpr const char* vtk_type_name<std::int32_t>() { return "Int32"; }
template <> constexpr const char* vtk_type_name<std::int64_t>() { return "Int64"; }
template <> constexpr const char* vtk_type_name<std::uint8_t>() { return "UInt8"; }

// The arrays of a VTU file in VTK's raw appended encoding: the XML names each array and its
// offset into the appended section, which holds, per array, its size in bytes as a UInt64 and
// then its values as they lie in memory. The header and the data are written in two passes over
// the same list, so the offsets follow from the sizes.
class AppendedArrays {
 public:
  // Adds an array of `count` items of type T with `components` values each, value(i, out)
  // appending item i's to `out`; returns its XML element.
  template <typename T, typename Value>
  std::string add(const std::string& attributes, std::size_t count, Value value, int components = 1) {
    const std::uint64_t bytes = std::uint64_t(count) * std::uint64_t(components) * sizeof(T);
    arrays_.push_back({"        <DataArray type=\"" + std::string(vtk_type_name<T>()) + "\" " + attributes +
                           " format=\"appended\" offset=\"" + std::to_string(offset_) + "\"/>\n",
                       [count, components, bytes, value](std::ostream& out) {
                         out.write(reinterpret_cast<const char*>(&bytes), sizeof bytes);
                         std::vector<T> buffer;
                         buffer.reserve(std::min<std::size_t>(count, chunk) * std::size_t(components));
                         for (std::size_t begin = 0; begin < count; begin += chunk) {
                           buffer.clear();
                           for (std::size_t i = begin; i < std::min(count, begin + chunk); ++i) value(i, buffer);
                           out.write(reinterpret_cast<const char*>(buffer.data()),
                                     std::streamsize(buffer.size() * sizeof(T)));
                         }
                       }});
    offset_ += sizeof(std::uint64_t) + bytes;
    return arrays_.back().element;
  }
  void write_data(std::ostream& out) const {
    for (const Array& array : arrays_) array.write(out);
  }

 private:
  static constexpr std::size_t chunk = 1 << 16;  // items converted per write
  struct Array {
    std::string element;
    std::function<void(std::ostream&)> write;
  };
  std::vector<Array> arrays_;
  std::uint64_t offset_ = 0;
};

// Adds a mesh's connectivity and offsets with index type I; returns their XML elements.
template <typename I>
std::string add_cells(AppendedArrays& arrays, const TetMesh& mesh) {
  const std::size_t tets = mesh.tets.size(), faces = mesh.boundary_faces.size();
  return arrays.add<I>("Name=\"connectivity\"", 4 * tets + 3 * faces, [&mesh, tets](std::size_t i, std::vector<I>& out) {
    out.push_back(I(i < 4 * tets ? mesh.tets[i / 4][i % 4] : mesh.boundary_faces[(i - 4 * tets) / 3][(i - 4 * tets) % 3]));
  }) + arrays.add<I>("Name=\"offsets\"", tets + faces, [tets](std::size_t c, std::vector<I>& out) {
    out.push_back(I(c < tets ? 4 * (c + 1) : 4 * tets + 3 * (c + 1 - tets)));
  });
}

}  // namespace

void write_tet_vtu(const std::string& path, const TetMesh& mesh, const std::vector<TetQualityFields>& given) {
  const std::vector<TetQualityFields> computed =
      given.size() == mesh.tets.size() ? std::vector<TetQualityFields>{} : mesh_qualities(mesh).fields;
  const std::vector<TetQualityFields>& qualities = given.size() == mesh.tets.size() ? given : computed;
  const std::size_t tets = mesh.tets.size(), faces = mesh.boundary_faces.size(), cells = tets + faces;
  static_assert(sizeof(Eigen::Vector3d) == 3 * sizeof(double), "points are written as they lie in memory");

  AppendedArrays arrays;
  const std::string points = arrays.add<double>("NumberOfComponents=\"3\"", mesh.vertices.size(), [&](std::size_t v, std::vector<double>& out) {
    out.insert(out.end(), mesh.vertices[v].data(), mesh.vertices[v].data() + 3);
  }, 3);
  // Cell fields: the tetrahedra's, then the triangles' (region 0, boundary ids 0 on tetrahedra,
  // qualities -1 on triangles), the qualities to a viewer's precision.
  std::string cell_data = arrays.add<std::int32_t>("Name=\"region\"", cells, [&](std::size_t c, std::vector<std::int32_t>& out) {
    out.push_back(c < tets ? mesh.tet_regions[c] : 0);
  });
  cell_data += arrays.add<std::int32_t>("Name=\"boundary_id\"", cells, [&](std::size_t c, std::vector<std::int32_t>& out) {
    out.push_back(c < tets ? 0 : mesh.boundary_ids[c - tets]);
  });
  const auto add_quality = [&](const char* name, float TetQualityFields::*field) {
    cell_data += arrays.add<float>("Name=\"" + std::string(name) + "\"", cells, [&, field](std::size_t c, std::vector<float>& out) {
      out.push_back(c < tets ? qualities[c].*field : -1.0f);
    });
  };
  add_quality("min_dihedral_deg", &TetQualityFields::min_dihedral_deg);
  add_quality("max_dihedral_deg", &TetQualityFields::max_dihedral_deg);
  add_quality("joe_liu", &TetQualityFields::joe_liu);
  add_quality("radius_ratio", &TetQualityFields::radius_ratio);
  const bool int32_fits = 4 * tets + 3 * faces <= std::size_t(std::numeric_limits<std::int32_t>::max());
  std::string cell_arrays = int32_fits ? add_cells<std::int32_t>(arrays, mesh) : add_cells<std::int64_t>(arrays, mesh);
  cell_arrays += arrays.add<std::uint8_t>("Name=\"types\"", cells, [tets](std::size_t c, std::vector<std::uint8_t>& out) {
    out.push_back(c < tets ? 10 : 5);  // VTK_TETRA, VTK_TRIANGLE
  });

  write_file_atomically(path, [&](std::ostream& out) {
    const bool little_endian = [] {
      const std::uint16_t one = 1;
      return *reinterpret_cast<const unsigned char*>(&one) == 1;
    }();
    out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\""
        << (little_endian ? "LittleEndian" : "BigEndian") << "\" header_type=\"UInt64\">\n"
        << "  <UnstructuredGrid>\n    <Piece NumberOfPoints=\"" << mesh.vertices.size() << "\" NumberOfCells=\""
        << cells << "\">\n      <Points>\n" << points << "      </Points>\n"
        << "      <CellData Scalars=\"region\">\n" << cell_data << "      </CellData>\n"
        << "      <Cells>\n" << cell_arrays << "      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n  <AppendedData encoding=\"raw\">\n   _";
    arrays.write_data(out);
    out << "\n  </AppendedData>\n</VTKFile>\n";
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

  // Vertices are the nodes the tetrahedra use, numbered in node tag order. (A tree of the tags
  // took a third of `molmesh quality`'s time on 5.35 million tetrahedra.)
  std::vector<std::size_t> used;
  used.reserve(4 * file.tetrahedra.size());
  for (const MshTetrahedron& tet : file.tetrahedra) used.insert(used.end(), tet.nodes.begin(), tet.nodes.end());
  sort_unique(used);
  std::unordered_map<std::size_t, int> index_of;
  index_of.reserve(used.size());
  TetMesh mesh;
  mesh.vertices.reserve(used.size());
  for (const std::size_t node : used) {
    index_of.emplace(node, int(mesh.vertices.size()));
    const std::array<double, 3>& x = file.nodes.at(node);
    mesh.vertices.emplace_back(x[0], x[1], x[2]);
  }
  mesh.tets.reserve(file.tetrahedra.size());
  mesh.tet_regions.reserve(file.tetrahedra.size());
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
