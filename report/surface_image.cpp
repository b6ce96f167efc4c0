#include "report/surface_image.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <set>

#include "mesher/core/mesh_ids.hpp"
#include "report/cairo_canvas.hpp"

namespace molmesh::report {

namespace {

const char* residue_class(const std::string& residue) {
  static const std::set<std::string> acidic{"ASP", "GLU", "ASH", "GLH"};
  static const std::set<std::string> basic{"LYS", "ARG", "HIS", "HIP", "HID", "HIE", "LYN"};
  static const std::set<std::string> polar{"SER", "THR", "ASN", "GLN", "TYR", "CYS", "CYX"};
  static const std::set<std::string> apolar{"ALA", "VAL", "LEU", "ILE", "MET", "PHE", "TRP", "PRO", "GLY"};
  if (acidic.count(residue)) return "acidic residue";
  if (basic.count(residue)) return "basic residue";
  if (polar.count(residue)) return "polar residue";
  if (apolar.count(residue)) return "apolar residue";
  return "other (ligand, ion, nucleotide)";
}

Color fixed_category_color(const std::string& name, std::size_t index) {
  if (name == "acidic residue") return {0.84, 0.19, 0.15};
  if (name == "basic residue") return {0.17, 0.38, 0.80};
  if (name == "polar residue") return {0.40, 0.74, 0.39};
  if (name == "apolar residue") return {0.92, 0.92, 0.88};
  if (name == "other (ligand, ion, nucleotide)") return {0.62, 0.45, 0.72};
  return category_color(index);
}

constexpr Color highlight_color{0.95, 0.10, 0.75};  // magenta: apart from every category colour

struct Camera {
  Eigen::Vector3d right, up, toward_viewer, center;
  double scale = 1.0;        // pixels per Å
  double pixel_center = 0.0; // the picture's centre, pixels

  Eigen::Vector3d project(const Eigen::Vector3d& p) const {  // pixel x, pixel y (down), depth (up: nearer)
    const Eigen::Vector3d d = p - center;
    return {pixel_center + scale * d.dot(right), pixel_center - scale * d.dot(up), d.dot(toward_viewer)};
  }
};

Camera fit_camera(const TriangleMesh& mesh, const Eigen::Vector3d& toward_viewer, int pixels) {
  Camera camera;
  camera.toward_viewer = toward_viewer.normalized();
  const Eigen::Vector3d world_up =
      std::abs(camera.toward_viewer.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitY();
  camera.right = world_up.cross(camera.toward_viewer).normalized();
  camera.up = camera.toward_viewer.cross(camera.right);
  Eigen::Vector3d low = Eigen::Vector3d::Constant(std::numeric_limits<double>::max()), high = -low;
  for (const auto& v : mesh.vertices) {
    low = low.cwiseMin(v);
    high = high.cwiseMax(v);
  }
  camera.center = 0.5 * (low + high);
  double extent = 0.0;
  for (const auto& v : mesh.vertices)
    extent = std::max({extent, std::abs((v - camera.center).dot(camera.right)),
                       std::abs((v - camera.center).dot(camera.up))});
  camera.pixel_center = 0.5 * pixels;
  camera.scale = extent > 0.0 ? 0.46 * pixels / extent : 1.0;
  return camera;
}

std::vector<Eigen::Vector3d> area_weighted_vertex_normals(const TriangleMesh& mesh) {
  std::vector<Eigen::Vector3d> normals(mesh.vertices.size(), Eigen::Vector3d::Zero());
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d n = (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    for (int corner : t) normals[corner] += n;
  }
  for (auto& n : normals)
    if (n.norm() > 0.0) n.normalize();
  return normals;
}

// The picture at `samples` × `samples` pixels: colour per pixel (background where nothing is).
std::vector<Color> rasterize(const TriangleMesh& mesh, const std::vector<Color>& face_colors, const Camera& camera,
                             int samples) {
  std::vector<Color> image(std::size_t(samples) * samples, background_color);
  std::vector<double> depth(image.size(), -std::numeric_limits<double>::infinity());
  const std::vector<Eigen::Vector3d> normals = area_weighted_vertex_normals(mesh);
  // Light from above left, in front: the usual illustration convention.
  const Eigen::Vector3d light = (camera.toward_viewer + 0.6 * camera.up - 0.4 * camera.right).normalized();
  std::vector<Eigen::Vector3d> projected(mesh.vertices.size());
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) projected[v] = camera.project(mesh.vertices[v]);

  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const auto& t = mesh.triangles[f];
    const Eigen::Vector3d &a = projected[t[0]], &b = projected[t[1]], &c = projected[t[2]];
    // Twice the signed screen area; pixel y points down, so a front face has a negative one.
    const double area = (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
    if (area >= 0.0) continue;
    const int x0 = std::max(0, int(std::floor(std::min({a.x(), b.x(), c.x()}))));
    const int x1 = std::min(samples - 1, int(std::ceil(std::max({a.x(), b.x(), c.x()}))));
    const int y0 = std::max(0, int(std::floor(std::min({a.y(), b.y(), c.y()}))));
    const int y1 = std::min(samples - 1, int(std::ceil(std::max({a.y(), b.y(), c.y()}))));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double px = x + 0.5, py = y + 0.5;
        // Barycentric weights of a, b, c: sub-areas opposite each corner over the whole.
        const double wa = ((b.x() - px) * (c.y() - py) - (c.x() - px) * (b.y() - py)) / area;
        const double wb = ((c.x() - px) * (a.y() - py) - (a.x() - px) * (c.y() - py)) / area;
        const double wc = 1.0 - wa - wb;
        if (wa < 0.0 || wb < 0.0 || wc < 0.0) continue;
        const double z = wa * a.z() + wb * b.z() + wc * c.z();
        const std::size_t pixel = std::size_t(y) * samples + x;
        if (z <= depth[pixel]) continue;
        depth[pixel] = z;
        const Eigen::Vector3d normal = wa * normals[t[0]] + wb * normals[t[1]] + wc * normals[t[2]];
        const double lambert = std::max(0.0, normal.normalized().dot(light));
        const double shade = 0.35 + 0.65 * lambert;
        const Color& base = face_colors[f];
        image[pixel] = {base.r * shade, base.g * shade, base.b * shade};
      }
  }
  return image;
}

// Averages `factor` × `factor` blocks of `samples` and copies them into the canvas at (left, top).
void blit_downsampled(const std::vector<Color>& samples, int size, int factor, const Canvas& canvas, int left,
                      int top) {
  cairo_surface_flush(canvas.surface());
  unsigned char* data = cairo_image_surface_get_data(canvas.surface());
  const int stride = cairo_image_surface_get_stride(canvas.surface());
  const int pixels = size / factor;
  for (int y = 0; y < pixels; ++y)
    for (int x = 0; x < pixels; ++x) {
      Color sum;
      for (int dy = 0; dy < factor; ++dy)
        for (int dx = 0; dx < factor; ++dx) {
          const Color& c = samples[std::size_t(y * factor + dy) * size + (x * factor + dx)];
          sum = {sum.r + c.r, sum.g + c.g, sum.b + c.b};
        }
      const double n = factor * factor;
      auto channel = [&](double v) { return std::uint32_t(std::clamp(v / n, 0.0, 1.0) * 255.0 + 0.5); };
      auto* row = reinterpret_cast<std::uint32_t*>(data + std::size_t(top + y) * stride);
      row[left + x] = (channel(sum.r) << 16) | (channel(sum.g) << 8) | channel(sum.b);
    }
  cairo_surface_mark_dirty(canvas.surface());
}

void draw_legend(const Canvas& canvas, const FaceCategories& categories, const std::vector<Color>& colors,
                 double left, double top) {
  cairo_t* cr = canvas.context();
  for (std::size_t i = 0; i < categories.names.size(); ++i) {
    const double y = top + 30.0 * double(i);
    canvas.set_color(colors[i]);
    cairo_rectangle(cr, left, y, 20, 20);
    cairo_fill_preserve(cr);
    canvas.set_color(ink_color);
    cairo_set_line_width(cr, 1.0);
    cairo_stroke(cr);
    canvas.text(categories.names[i], left + 30, y + 10, 16, 0.0, 0.5);
  }
}

}  // namespace

FaceCategories surface_face_categories(const TriangleMesh& mesh, const std::vector<std::size_t>& owners,
                                       const Molecule& molecule, const std::vector<int>& face_ids) {
  std::set<std::string> chains;
  for (const Atom& atom : molecule.atoms) chains.insert(atom.chain);
  const bool by_chain = chains.size() > 1;
  auto chain_label = [](const std::string& chain) { return "chain " + (chain.empty() ? std::string("(none)") : chain); };

  FaceCategories result;
  // Categories in a fixed order (sorted chain names, or the classes in their legend order), so
  // the colours do not depend on which triangle comes first.
  if (by_chain) {
    for (const std::string& chain : chains) result.names.push_back(chain_label(chain));
  } else {
    for (const char* name : {"acidic residue", "basic residue", "polar residue", "apolar residue",
                             "other (ligand, ion, nucleotide)"})
      result.names.push_back(name);
  }
  // Each vertex's category, once; every one is among the names listed.
  std::vector<int> vertex_category(mesh.vertices.size());
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    const Atom& atom = molecule.atoms.at(owners.at(v));
    const std::string name = by_chain ? chain_label(atom.chain) : residue_class(atom.residue_name);
    vertex_category[v] = int(std::find(result.names.begin(), result.names.end(), name) - result.names.begin());
  }
  const int reactive = face_ids.empty() ? -1 : int(result.names.size());
  if (reactive >= 0) result.names.push_back("reactive patch");
  result.face_category.resize(mesh.triangles.size());
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    if (reactive >= 0 && mesh_ids::is_active_site(face_ids.at(f))) {
      result.face_category[f] = reactive;
      continue;
    }
    const auto& t = mesh.triangles[f];
    const int a = vertex_category[std::size_t(t[0])], b = vertex_category[std::size_t(t[1])],
              c = vertex_category[std::size_t(t[2])];
    result.face_category[f] = (b == c && a != b) ? b : a;
  }
  // Leave out legend entries no triangle uses (keeping indices valid by remapping).
  std::vector<bool> used(result.names.size(), false);
  for (int category : result.face_category) used[std::size_t(category)] = true;
  std::vector<int> remap(result.names.size(), -1);
  std::vector<std::string> names;
  for (std::size_t i = 0; i < result.names.size(); ++i)
    if (used[i]) {
      remap[i] = int(names.size());
      names.push_back(result.names[i]);
      result.highlighted.push_back(int(i) == reactive);
    }
  for (int& category : result.face_category) category = remap[std::size_t(category)];
  result.names = std::move(names);
  return result;
}

void write_surface_png(const std::string& path, const TriangleMesh& mesh, const FaceCategories& categories,
                       const SurfaceView& view) {
  constexpr int supersampling = 2;
  constexpr int legend_width = 320, title_height = 50;
  std::vector<Color> colors;
  for (std::size_t i = 0; i < categories.names.size(); ++i)
    colors.push_back(categories.highlighted.at(i) ? highlight_color : fixed_category_color(categories.names[i], i));
  std::vector<Color> face_colors(mesh.triangles.size());
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f)
    face_colors[f] = colors.at(std::size_t(categories.face_category.at(f)));

  const int samples = view.size * supersampling;
  const Camera camera = fit_camera(mesh, view.toward_viewer, samples);
  const std::vector<Color> image = rasterize(mesh, face_colors, camera, samples);

  const Canvas canvas(view.size + legend_width, view.size + title_height);
  blit_downsampled(image, samples, supersampling, canvas, 0, title_height);
  canvas.set_color(ink_color);
  canvas.text(view.title, 20, 25, 20, 0.0, 0.5);
  draw_legend(canvas, categories, colors, view.size + 10.0, title_height + 20.0);
  canvas.write_png(path);
}

}  // namespace molmesh::report
