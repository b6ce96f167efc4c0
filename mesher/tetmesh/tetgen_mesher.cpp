#include "mesher/tetmesh/tetgen_mesher.hpp"

#define TETLIBRARY
#include <tetgen.h>

#include <dlfcn.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include "mesher/core/error.hpp"
#include "mesher/core/mesh_ids.hpp"
#include "mesher/core/parallel.hpp"
#include "mesher/surface/self_intersection.hpp"
#include "mesher/tetmesh/outer_sphere.hpp"
#include "mesher/tetmesh/weld_vertices.hpp"

namespace molmesh {

double winding_number(const TriangleMesh& surface, const Eigen::Vector3d& point) {
  // Van Oosterom-Strackee: the solid angle of a triangle seen from the point.
  double total = 0.0;
  for (const auto& t : surface.triangles) {
    const Eigen::Vector3d a = surface.vertices[t[0]] - point, b = surface.vertices[t[1]] - point,
                          c = surface.vertices[t[2]] - point;
    const double la = a.norm(), lb = b.norm(), lc = c.norm();
    const double numerator = a.dot(b.cross(c));
    const double denominator = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
    total += 2.0 * std::atan2(numerator, denominator);
  }
  return total / (4.0 * M_PI);
}

namespace {

struct Seed {
  Eigen::Vector3d point;
  int region;  // mesh_ids::solvent or mesh_ids::molecule
};

// Two seeds per component, one on each side, each verified by the winding number. Candidate
// triangles are tried largest first, since a large triangle leaves room for the step.
std::vector<Seed> region_seeds(const TriangleMesh& surface) {
  std::vector<Seed> seeds;
  const std::vector<SurfaceComponent> components = surface_components(surface);
  for (std::size_t c = 0; c < components.size(); ++c) {
    std::vector<std::size_t> candidates = components[c].triangles;
    auto area = [&](std::size_t f) {
      const auto& t = surface.triangles[f];
      return (surface.vertices[t[1]] - surface.vertices[t[0]]).cross(surface.vertices[t[2]] - surface.vertices[t[0]]).norm();
    };
    const std::size_t tries = std::min<std::size_t>(candidates.size(), 12);
    std::partial_sort(candidates.begin(), candidates.begin() + std::ptrdiff_t(tries), candidates.end(),
                      [&](std::size_t x, std::size_t y) { return area(x) > area(y); });
    bool found[2] = {false, false};  // solvent side, molecule side
    for (std::size_t k = 0; k < tries && !(found[0] && found[1]); ++k) {
      const auto& t = surface.triangles[candidates[k]];
      const Eigen::Vector3d &a = surface.vertices[t[0]], &b = surface.vertices[t[1]], &cc = surface.vertices[t[2]];
      const Eigen::Vector3d centroid = (a + b + cc) / 3.0;
      const Eigen::Vector3d normal = (b - a).cross(cc - a).normalized();
      // A fraction of the triangle's inradius: well off the facet, yet nearer to it than to any
      // other facet the surface's features allow.
      const double shortest = std::min({(b - a).norm(), (cc - b).norm(), (a - cc).norm()});
      const double step = 0.1 * shortest;
      for (int side = 0; side < 2; ++side) {
        if (found[side]) continue;
        const Eigen::Vector3d p = centroid + (side == 0 ? step : -step) * normal;
        const double w = winding_number(surface, p);
        const double expected = side == 0 ? 0.0 : 1.0;
        if (std::abs(w - expected) < 0.25) {
          seeds.push_back({p, side == 0 ? mesh_ids::solvent : mesh_ids::molecule});
          found[side] = true;
        }
      }
    }
    if (!(found[0] && found[1]))
      throw InputError("cannot place region seeds beside surface component " + std::to_string(c) + " (" +
                       std::to_string(components[c].triangles.size()) + " triangles enclosing " +
                       std::to_string(std::abs(components[c].volume)) +
                       " Å³; its winding number is not 0/1 on either side: the surface is not closed, self-intersects "
                       "or is too thin to step off); try a finer --spacing, or leave out tiny components with "
                       "--min-component-volume");
  }
  return seeds;
}

// Mean length of the surface edges at each vertex.
std::vector<double> mean_edge_lengths(const TriangleMesh& mesh) {
  std::vector<double> sum(mesh.vertices.size(), 0.0);
  std::vector<int> count(mesh.vertices.size(), 0);
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      const double length = (mesh.vertices[a] - mesh.vertices[b]).norm();
      sum[a] += length;
      sum[b] += length;
      count[a] += 1;
      count[b] += 1;
    }
  for (std::size_t v = 0; v < sum.size(); ++v) sum[v] = count[v] ? sum[v] / count[v] : 0.0;
  return sum;
}

// Boundary recovery can leave Steiner points inside holes once the holes are carved out; they
// belong to no tetrahedron. Input vertices always stay (and keep their indices).
void remove_unused_steiner_points(TetMesh& mesh, std::size_t input_vertices) {
  std::vector<bool> used(mesh.vertices.size(), false);
  for (const auto& t : mesh.tets)
    for (int c : t) used[std::size_t(c)] = true;
  std::vector<int> new_index(mesh.vertices.size(), -1);
  std::size_t kept = 0;
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
    if (v < input_vertices || used[v]) {
      mesh.vertices[kept] = mesh.vertices[v];
      new_index[v] = int(kept++);
    }
  if (kept == mesh.vertices.size()) return;
  mesh.vertices.resize(kept);
  for (auto& t : mesh.tets)
    for (int& c : t) c = new_index[std::size_t(c)];
}

// The Gmsh library bundles its own, different build of TetGen and exports its tetgenmesh
// symbols; linked normally, TetGen's internal calls would bind to Gmsh's copies and crash. So
// TetGen is loaded privately (RTLD_DEEPBIND: it binds to its own symbols first) and its entry
// point looked up by its mangled name.
using Tetrahedralize = void (*)(char*, tetgenio*, tetgenio*, tetgenio*, tetgenio*);

Tetrahedralize load_tetgen() {
  static const Tetrahedralize entry = [] {
    void* library = nullptr;
    std::string tried;
    for (const char* name : {MOLMESH_TETGEN_LIBRARY, "libtet.so.1.5", "libtet.so"}) {
      library = ::dlopen(name, RTLD_NOW | RTLD_LOCAL | RTLD_DEEPBIND);
      if (library) break;
      tried += std::string(tried.empty() ? "" : ", ") + name;
    }
    if (!library)
      throw std::runtime_error("cannot load the TetGen library (tried " + tried +
                               "); install the Debian package libtet1.5-dev");
    void* symbol = ::dlsym(library, "_Z14tetrahedralizePcP8tetgenioS1_S1_S1_");
    if (!symbol) throw std::runtime_error("the TetGen library lacks tetrahedralize(char*, tetgenio*, ...)");
    return reinterpret_cast<Tetrahedralize>(symbol);
  }();
  return entry;
}

}  // namespace

double regular_tetrahedron_edge(double volume) { return std::cbrt(6.0 * std::sqrt(2.0) * volume); }

double vertex_weld_tolerance(const TriangleMesh& sphere) {
  return 1e-6 * (circumradius(sphere.vertices, Eigen::Vector3d::Zero()) + 1.0);
}

void check_meshable(const TriangleMesh& molecular_surface, const TriangleMesh& sphere) {
  const SurfaceTopology topology = surface_topology(molecular_surface);
  if (!topology.closed_oriented_manifold())
    throw InputError("the molecular surface is not a closed oriented manifold (" + std::to_string(topology.boundary_edges) +
                     " boundary edges, " + std::to_string(topology.non_manifold_edges) + " non-manifold edges, " +
                     std::to_string(topology.non_manifold_vertices) + " non-manifold vertices), so it bounds no volume "
                     "TetGen can mesh; try another --spacing (finer, or 10% off: the defect depends on the grid)");
  WeldReport weld;
  weld_close_vertices(molecular_surface, vertex_weld_tolerance(sphere), &weld);
  if (weld.merged_vertices > 0)
    throw std::invalid_argument("tetgen_volume_mesh: the surface has " + std::to_string(weld.merged_vertices) +
                                " near-duplicate vertices; weld them first (weld_close_vertices)");
  const std::size_t limit = 100000;
  const std::size_t pairs = self_intersections(molecular_surface, limit).size();
  if (pairs > 0)
    throw InputError("the molecular surface intersects itself (" + std::string(pairs >= limit ? "at least " : "") +
                     std::to_string(pairs) + " pairs of triangles), which TetGen cannot mesh; use a finer --spacing "
                     "(or one 10% off: the defect depends on the grid)");
  const Eigen::Vector3d center = [&] {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (const auto& v : sphere.vertices) sum += v / double(sphere.vertices.size());
    return sum;
  }();
  if (circumradius(molecular_surface.vertices, center) >= inscribed_radius(sphere, center))
    throw InputError("the outer sphere does not enclose the molecular surface; use a larger --outer-radius");
}

namespace {

std::string tetgen_failure(int code) {
  switch (code) {
    case 1: return "TetGen ran out of memory; use a coarser --spacing or a smaller outer sphere";
    case 3: return "TetGen found the input surfaces intersecting; use a finer --spacing";
    case 4: return "TetGen found a very small input feature; use a finer --spacing";
    case 5: return "TetGen found two input facets too close together; use a finer --spacing or a larger outer sphere";
    case 10: return "TetGen rejected the input surface";
    default: return "TetGen failed with internal error " + std::to_string(code);
  }
}

std::string format_number(double value) {
  std::ostringstream out;
  out.precision(6);
  out << value;
  return out.str();
}

// The quality switches every TetGen run here shares: q with the radius-edge and dihedral bounds,
// o/ with the optimisation's.
std::string quality_switches(const TetgenOptions& options) {
  return "q" + format_number(options.max_radius_edge_ratio) + "/" + format_number(options.min_dihedral_deg) + "o/" +
         format_number(options.optimize_above_dihedral_deg);
}

// Facet abc as one triangle, in TetGen's memory (tetgenio frees it).
void set_triangle_facet(tetgenio::facet& facet, int a, int b, int c) {
  facet.numberofpolygons = 1;
  facet.polygonlist = new tetgenio::polygon[1];
  facet.numberofholes = 0;
  facet.holelist = nullptr;
  facet.polygonlist[0].numberofvertices = 3;
  facet.polygonlist[0].vertexlist = new int[3]{a, b, c};
}

struct TetgenResult {
  std::vector<double> points;   // 3 per point
  std::vector<int> tets;        // 4 corners per tetrahedron
  std::vector<double> regions;  // region attribute per tetrahedron
};

bool write_all(int descriptor, const void* data, std::size_t bytes) {
  const char* p = static_cast<const char*>(data);
  while (bytes > 0) {
    const ssize_t n = ::write(descriptor, p, bytes);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    bytes -= std::size_t(n);
  }
  return true;
}

// The child: runs TetGen, sends the mesh down `data`, exits with 0, or 100 + TetGen's error code.
[[noreturn]] void tetgen_child(const std::string& switches, tetgenio& in, int data, int messages) {
  ::dup2(messages, STDOUT_FILENO);
  ::dup2(messages, STDERR_FILENO);
  // A TetGen process started from another thread at the same time inherited this one's pipes
  // and this one inherited its: keep only our own, so each parent sees its child's end of file.
  constexpr int data_descriptor = 3;
  if (data != data_descriptor) ::dup2(data, data_descriptor);
  ::close_range(data_descriptor + 1, ~0u, 0);
  data = data_descriptor;
  std::vector<char> buffer(switches.begin(), switches.end());
  buffer.push_back('\0');
  tetgenio out;
  int code = 0;
  try {
    load_tetgen()(buffer.data(), &in, &out, nullptr, nullptr);
  } catch (int error) {
    code = error;
  } catch (...) {
    code = 2;
  }
  std::fflush(stdout);
  if (code != 0) ::_exit(100 + std::min(code, 99));
  if (out.numberofcorners < 4) ::_exit(99);
  const std::int64_t header[2] = {out.numberofpoints, out.numberoftetrahedra};
  std::vector<int> tets(4 * std::size_t(out.numberoftetrahedra));
  std::vector<double> regions(std::size_t(out.numberoftetrahedra));
  for (std::size_t t = 0; t < regions.size(); ++t) {
    for (std::size_t c = 0; c < 4; ++c) tets[4 * t + c] = out.tetrahedronlist[std::size_t(out.numberofcorners) * t + c];
    // Without switch A there are no attributes, and every region is 0.
    if (out.numberoftetrahedronattributes > 0)
      regions[t] = out.tetrahedronattributelist[std::size_t(out.numberoftetrahedronattributes) * t];
  }
  const bool sent = write_all(data, header, sizeof header) &&
                    write_all(data, out.pointlist, sizeof(double) * 3 * std::size_t(out.numberofpoints)) &&
                    write_all(data, tets.data(), sizeof(int) * tets.size()) &&
                    write_all(data, regions.data(), sizeof(double) * regions.size());
  ::_exit(sent ? 0 : 98);
}

// Runs TetGen in a child process. TetGen 1.5.0 frees its memory twice when it gives up on an
// input (terminatetetgen, then its caller), which would crash molmesh instead of reporting the
// problem; in a child only the child dies, and its exit status and TetGen's own message say why.
TetgenResult run_tetgen(const std::string& switches, tetgenio& in) {
  load_tetgen();  // fail here, in the parent, when the library is missing
  int data[2], messages[2];
  if (::pipe(data) != 0) throw std::runtime_error("cannot create a pipe for TetGen");
  if (::pipe(messages) != 0) {
    ::close(data[0]);
    ::close(data[1]);
    throw std::runtime_error("cannot create a pipe for TetGen");
  }
  std::fflush(stdout);
  std::fflush(stderr);
  const pid_t child = ::fork();
  if (child < 0) {
    for (int d : {data[0], data[1], messages[0], messages[1]}) ::close(d);
    throw std::runtime_error("cannot start a process for TetGen");
  }
  if (child == 0) {
    ::close(data[0]);
    ::close(messages[0]);
    tetgen_child(switches, in, data[1], messages[1]);
  }
  ::close(data[1]);
  ::close(messages[1]);

  // Read both pipes until the child closes them, so neither can fill up and block it.
  std::vector<char> bytes, text;
  pollfd fds[2] = {{data[0], POLLIN, 0}, {messages[0], POLLIN, 0}};
  int open = 2;
  char chunk[1 << 16];
  while (open > 0) {
    if (::poll(fds, 2, -1) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    for (int k = 0; k < 2; ++k) {
      if (fds[k].fd < 0 || !(fds[k].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      const ssize_t n = ::read(fds[k].fd, chunk, sizeof chunk);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        ::close(fds[k].fd);
        fds[k].fd = -1;
        --open;
        continue;
      }
      (k == 0 ? bytes : text).insert((k == 0 ? bytes : text).end(), chunk, chunk + n);
    }
  }
  for (const auto& fd : fds)
    if (fd.fd >= 0) ::close(fd.fd);
  int status = 0;
  while (::waitpid(child, &status, 0) < 0 && errno == EINTR) {
  }

  // TetGen's last words, for the error message.
  std::string said(text.begin(), text.end());
  while (!said.empty() && (said.back() == '\n' || said.back() == ' ')) said.pop_back();
  if (said.size() > 400) said = "..." + said.substr(said.size() - 400);
  const std::string quoted = said.empty() ? "" : " (TetGen: " + said + ")";
  if (WIFSIGNALED(status))
    throw InputError("TetGen gave up on the input and crashed (signal " + std::to_string(WTERMSIG(status)) + ")" + quoted +
                     "; the molecular surface probably intersects itself or has facets too close together: try another "
                     "--spacing");
  const int exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (exit_code >= 100) {
    const int code = exit_code - 100;
    if (code == 1) throw std::bad_alloc();
    if (code == 2) throw std::runtime_error(tetgen_failure(code) + quoted);
    throw InputError(tetgen_failure(code) + quoted);
  }
  if (exit_code != 0) throw std::runtime_error("TetGen's process failed (status " + std::to_string(exit_code) + ")" + quoted);

  TetgenResult result;
  std::int64_t header[2];
  if (bytes.size() < sizeof header) throw std::runtime_error("TetGen's process sent no mesh");
  std::memcpy(header, bytes.data(), sizeof header);
  const std::size_t points = std::size_t(header[0]), tets = std::size_t(header[1]);
  const std::size_t expected = sizeof header + sizeof(double) * 3 * points + sizeof(int) * 4 * tets + sizeof(double) * tets;
  if (bytes.size() != expected) throw std::runtime_error("TetGen's process sent a truncated mesh");
  const char* p = bytes.data() + sizeof header;
  result.points.resize(3 * points);
  std::memcpy(result.points.data(), p, sizeof(double) * result.points.size());
  p += sizeof(double) * result.points.size();
  result.tets.resize(4 * tets);
  std::memcpy(result.tets.data(), p, sizeof(int) * result.tets.size());
  p += sizeof(int) * result.tets.size();
  result.regions.resize(tets);
  std::memcpy(result.regions.data(), p, sizeof(double) * tets);
  return result;
}

}  // namespace

namespace {

// One region of the domain as TetGen meshes it: the molecular surface, with the sphere for the
// solvent; seeds give the region's attribute, holes carve out the other side.
struct RegionBlock {
  bool with_sphere = false;
  std::vector<Seed> regions, holes;
};

struct BlockResult {
  TetMesh mesh;
  std::size_t reoriented = 0;
};

// TetGen's target edge length (switch m) at every input vertex: the molecular surface's, then
// the sphere's.
struct Sizing {
  std::vector<double> surface;  // per molecular-surface vertex
  double outer = 0.0;           // at every sphere vertex
};

Sizing sizing_field(const TriangleMesh& molecular_surface, const std::vector<int>& surface_ids,
                    const TriangleMesh& sphere, const TetgenOptions& options) {
  Sizing sizing;
  const std::vector<double> sphere_edges = mean_edge_lengths(sphere);
  double sphere_mean = 0.0;
  for (double e : sphere_edges) sphere_mean += e / double(sphere_edges.size());
  sizing.outer = options.outer_size > 0.0 ? options.outer_size : sphere_mean;
  std::vector<bool> on_active_site(molecular_surface.vertices.size(), false);
  for (std::size_t f = 0; f < molecular_surface.triangles.size(); ++f)
    if (mesh_ids::is_active_site(surface_ids[f]))
      for (int c : molecular_surface.triangles[f]) on_active_site[std::size_t(c)] = true;
  sizing.surface = mean_edge_lengths(molecular_surface);
  for (std::size_t v = 0; v < sizing.surface.size(); ++v)
    sizing.surface[v] *= on_active_site[v] ? options.active_site_size_factor : options.surface_size_factor;
  if (options.max_volume > 0.0) {
    // TetGen rejects a refinement point closer to a vertex than its size, so sizes above the
    // volume bound's edge keep it from splitting the tetrahedra the bound asks it to split.
    const double edge = regular_tetrahedron_edge(options.max_volume);
    sizing.outer = std::min(sizing.outer, edge);
    for (double& size : sizing.surface) size = std::min(size, edge);
  }
  return sizing;
}

BlockResult mesh_region_block(const TriangleMesh& molecular_surface, const std::vector<int>& surface_ids,
                              const TriangleMesh& sphere, const RegionBlock& block, const std::string& switches,
                              const Sizing& sizing) {
  const std::size_t surface_vertices = molecular_surface.vertices.size();
  const std::size_t sphere_vertices = block.with_sphere ? sphere.vertices.size() : 0;
  const std::size_t sphere_faces = block.with_sphere ? sphere.triangles.size() : 0;
  const std::size_t input_vertices = surface_vertices + sphere_vertices;
  const std::size_t input_faces = molecular_surface.triangles.size() + sphere_faces;

  tetgenio in;
  in.firstnumber = 0;
  in.numberofpoints = int(input_vertices);
  in.pointlist = new REAL[3 * input_vertices];
  in.numberofpointmtrs = 1;
  in.pointmtrlist = new REAL[input_vertices];
  for (std::size_t v = 0; v < input_vertices; ++v) {
    const bool on_surface = v < surface_vertices;
    const Eigen::Vector3d& p = on_surface ? molecular_surface.vertices[v] : sphere.vertices[v - surface_vertices];
    for (int k = 0; k < 3; ++k) in.pointlist[3 * v + k] = p[k];
    in.pointmtrlist[v] = on_surface ? sizing.surface[v] : sizing.outer;
  }

  in.numberoffacets = int(input_faces);
  in.facetlist = new tetgenio::facet[input_faces];
  in.facetmarkerlist = new int[input_faces];
  for (std::size_t f = 0; f < input_faces; ++f) {
    const bool on_surface = f < molecular_surface.triangles.size();
    const auto& t = on_surface ? molecular_surface.triangles[f] : sphere.triangles[f - molecular_surface.triangles.size()];
    const int offset = on_surface ? 0 : int(surface_vertices);
    set_triangle_facet(in.facetlist[f], t[0] + offset, t[1] + offset, t[2] + offset);
    in.facetmarkerlist[f] = on_surface ? surface_ids[f] : mesh_ids::outer_boundary;
  }

  in.numberofregions = int(block.regions.size());
  in.regionlist = new REAL[5 * block.regions.size()];
  for (std::size_t r = 0; r < block.regions.size(); ++r) {
    for (int k = 0; k < 3; ++k) in.regionlist[5 * r + k] = block.regions[r].point[k];
    in.regionlist[5 * r + 3] = block.regions[r].region;
    in.regionlist[5 * r + 4] = -1.0;  // no per-region volume bound
  }
  in.numberofholes = int(block.holes.size());
  in.holelist = block.holes.empty() ? nullptr : new REAL[3 * block.holes.size()];
  for (std::size_t h = 0; h < block.holes.size(); ++h)
    for (int k = 0; k < 3; ++k) in.holelist[3 * h + k] = block.holes[h].point[k];

  const TetgenResult result = run_tetgen(switches, in);

  BlockResult block_result;
  TetMesh& mesh = block_result.mesh;
  const std::size_t points = result.points.size() / 3;
  if (points < input_vertices) throw std::runtime_error("TetGen returned fewer points than its input");
  mesh.vertices.resize(points);
  for (std::size_t v = 0; v < points; ++v)
    mesh.vertices[v] = Eigen::Vector3d(result.points[3 * v], result.points[3 * v + 1], result.points[3 * v + 2]);
  // TetGen snaps coordinates within about 1e-8 of zero; an input vertex further off than a
  // rounding error means it renumbered the input, which the boundary faces rely on. The input
  // coordinates are put back so the surfaces stay exactly the input ones.
  const double scale = circumradius(sphere.vertices, Eigen::Vector3d::Zero()) + 1.0;
  for (std::size_t v = 0; v < input_vertices; ++v) {
    const Eigen::Vector3d& p = v < surface_vertices ? molecular_surface.vertices[v] : sphere.vertices[v - surface_vertices];
    if ((mesh.vertices[v] - p).norm() > 1e-7 * scale)
      throw std::runtime_error("TetGen merged or renumbered input vertex " + std::to_string(v) +
                               " (weld_close_vertices removes near-duplicates beforehand)");
    mesh.vertices[v] = p;
  }
  mesh.tets.resize(result.regions.size());
  mesh.tet_regions.resize(mesh.tets.size());
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    for (std::size_t c = 0; c < 4; ++c) {
      const int corner = result.tets[4 * t + c];
      if (corner < 0 || std::size_t(corner) >= points) throw std::runtime_error("TetGen returned a corner out of range");
      mesh.tets[t][c] = corner;
    }
    mesh.tet_regions[t] = int(std::lround(result.regions[t]));
    if (mesh.tet_regions[t] != mesh_ids::solvent && mesh.tet_regions[t] != mesh_ids::molecule)
      throw std::runtime_error("TetGen left a region without a seed (attribute " + format_number(result.regions[t]) + ")");
  }
  block_result.reoriented = orient_positively(mesh);
  remove_unused_steiner_points(mesh, input_vertices);

  mesh.boundary_faces.reserve(input_faces);
  mesh.boundary_ids.reserve(input_faces);
  for (std::size_t f = 0; f < molecular_surface.triangles.size(); ++f) {
    mesh.boundary_faces.push_back(molecular_surface.triangles[f]);
    mesh.boundary_ids.push_back(surface_ids[f]);
  }
  for (std::size_t f = 0; f < sphere_faces; ++f) {
    const auto& t = sphere.triangles[f];
    const int offset = int(surface_vertices);
    mesh.boundary_faces.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
    mesh.boundary_ids.push_back(mesh_ids::outer_boundary);
  }

  const TetMeshCheck check = check_tet_mesh(mesh);
  if (!check.ok()) {
    std::ostringstream problem;
    problem << "the TetGen mesh of the " << (block.with_sphere ? "solvent" : "molecule") << " fails its checks: "
            << check.inverted << " inverted, " << check.degenerate << " degenerate tetrahedra; "
            << check.unused_vertices << " unused vertices; " << check.overused_faces
            << " faces in more than two tetrahedra; " << check.untagged_boundary_faces << " untagged boundary faces; "
            << check.untagged_interfaces << " untagged region interfaces; " << check.stray_tagged_faces
            << " surface triangles missing from the mesh; molecular surface "
            << (check.molecular_surface_closed ? "closed" : "NOT closed");
    throw std::runtime_error(problem.str());
  }
  return block_result;
}

}  // namespace

std::vector<TetMesh> tetgen_region_meshes(const TriangleMesh& molecular_surface, const std::vector<int>& surface_ids,
                                          const TriangleMesh& sphere, const TetgenOptions& options,
                                          TetgenReport* report) {
  if (surface_ids.size() != molecular_surface.triangles.size())
    throw std::invalid_argument("tetgen_volume_mesh: one boundary id per surface triangle expected");
  if (options.check_input) check_meshable(molecular_surface, sphere);

  // The solvent is carved out of the molecule's block and the molecule out of the solvent's.
  std::vector<RegionBlock> blocks(options.mesh_interior ? 2 : 1);
  blocks[0].with_sphere = true;
  for (const Seed& seed : region_seeds(molecular_surface)) {
    const bool solvent = seed.region == mesh_ids::solvent;
    (solvent ? blocks[0].regions : blocks[0].holes).push_back(seed);
    if (options.mesh_interior) (solvent ? blocks[1].holes : blocks[1].regions).push_back(seed);
  }

  const Sizing sizing = sizing_field(molecular_surface, surface_ids, sphere, options);

  // p: PLC; z: numbering from 0; A: region attributes; Y: keep both surfaces' triangles;
  // m: sizing from pointmtrlist; quality_switches; a: global volume bound; Q: quiet.
  std::string switches = "pzAYm" + quality_switches(options);
  if (options.max_volume > 0.0) switches += "a" + format_number(options.max_volume);
  switches += options.verbose ? "V" : "Q";

  // Each block in its own thread and TetGen process; chunk order fixes which error is reported.
  std::vector<BlockResult> results(blocks.size());
  parallel_for_chunks(blocks.size(), 1, resolve_thread_count(options.threads), [&](std::size_t begin, std::size_t end) {
    for (std::size_t b = begin; b < end; ++b)
      results[b] = mesh_region_block(molecular_surface, surface_ids, sphere, blocks[b], switches, sizing);
  });

  std::vector<TetMesh> meshes;
  if (report) *report = TetgenReport();
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    if (report) {
      report->region_seeds += blocks[b].regions.size();
      report->hole_seeds += blocks[b].holes.size();
      report->steiner_points += results[b].mesh.vertices.size() - molecular_surface.vertices.size() -
                                (blocks[b].with_sphere ? sphere.vertices.size() : 0);
      report->reoriented_tetrahedra += results[b].reoriented;
    }
    meshes.push_back(std::move(results[b].mesh));
  }
  if (report) {
    report->switches = switches;
    report->blocks = blocks.size();
  }
  return meshes;
}

TetMesh tetgen_volume_mesh(const TriangleMesh& molecular_surface, const std::vector<int>& surface_ids,
                           const TriangleMesh& sphere, const TetgenOptions& options, TetgenReport* report) {
  return merge_conforming_meshes(tetgen_region_meshes(molecular_surface, surface_ids, sphere, options, report),
                                 molecular_surface.vertices.size());
}

std::optional<TetMesh> tetrahedralize_polyhedron(const std::vector<Eigen::Vector3d>& points,
                                                 const std::vector<std::array<int, 3>>& facets,
                                                 const TetgenOptions& options) {
  tetgenio in;
  in.firstnumber = 0;
  in.numberofpoints = int(points.size());
  in.pointlist = new REAL[3 * points.size()];
  for (std::size_t v = 0; v < points.size(); ++v)
    for (int k = 0; k < 3; ++k) in.pointlist[3 * v + k] = points[v][k];
  in.numberoffacets = int(facets.size());
  in.facetlist = new tetgenio::facet[facets.size()];
  for (std::size_t f = 0; f < facets.size(); ++f) set_triangle_facet(in.facetlist[f], facets[f][0], facets[f][1], facets[f][2]);
  // As tetgen_region_meshes, without regions or sizing.
  const std::string switches = "pzY" + quality_switches(options) + (options.verbose ? "V" : "Q");
  TetgenResult result;
  try {
    result = run_tetgen(switches, in);
  } catch (const std::bad_alloc&) {
    throw;
  } catch (const std::exception&) {
    return std::nullopt;  // the caller keeps what it had
  }
  TetMesh mesh;
  const std::size_t count = result.points.size() / 3;
  if (count < points.size()) return std::nullopt;
  Eigen::Vector3d lower = points.empty() ? Eigen::Vector3d::Zero() : points[0], upper = lower;
  for (const Eigen::Vector3d& p : points) {
    lower = lower.cwiseMin(p);
    upper = upper.cwiseMax(p);
  }
  const double tolerance = 1e-9 * ((upper - lower).norm() + upper.cwiseAbs().maxCoeff() + 1.0);
  mesh.vertices.resize(count);
  for (std::size_t v = 0; v < count; ++v) {
    mesh.vertices[v] = Eigen::Vector3d(result.points[3 * v], result.points[3 * v + 1], result.points[3 * v + 2]);
    if (v < points.size()) {
      if ((mesh.vertices[v] - points[v]).norm() > tolerance) return std::nullopt;  // merged or renumbered
      mesh.vertices[v] = points[v];
    }
  }
  mesh.tets.resize(result.tets.size() / 4);
  for (std::size_t t = 0; t < mesh.tets.size(); ++t)
    for (std::size_t c = 0; c < 4; ++c) {
      const int corner = result.tets[4 * t + c];
      if (corner < 0 || std::size_t(corner) >= count) return std::nullopt;
      mesh.tets[t][c] = corner;
    }
  orient_positively(mesh);
  return mesh;
}

}  // namespace molmesh
