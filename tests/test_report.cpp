// The PNG reports, checked by reading the pictures back (with cairo, independently of how they
// were drawn): where a sphere and a shell must appear, in which colours, and the geometry of the
// cut and the axis ticks they rest on.

#include <cairo.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>

#include "mesher/core/error.hpp"
#include "mesher/core/mesh_ids.hpp"
#include "mesher/tetmesh/outer_sphere.hpp"
#include "mesher/tetmesh/tetgen_mesher.hpp"
#include "report/mesh_cut_image.hpp"
#include "report/plots.hpp"
#include "report/surface_image.hpp"

namespace molmesh {
namespace {

struct Pixel {
  double r, g, b;
};

// A decoded PNG.
class Picture {
 public:
  explicit Picture(const std::string& path) : surface_(cairo_image_surface_create_from_png(path.c_str())) {}
  ~Picture() { cairo_surface_destroy(surface_); }
  bool ok() const { return cairo_surface_status(surface_) == CAIRO_STATUS_SUCCESS; }
  int width() const { return cairo_image_surface_get_width(surface_); }
  int height() const { return cairo_image_surface_get_height(surface_); }
  Pixel at(int x, int y) const {
    const unsigned char* data = cairo_image_surface_get_data(surface_);
    const auto value =
        *reinterpret_cast<const std::uint32_t*>(data + std::size_t(y) * cairo_image_surface_get_stride(surface_) + 4 * x);
    return {((value >> 16) & 255) / 255.0, ((value >> 8) & 255) / 255.0, (value & 255) / 255.0};
  }

 private:
  cairo_surface_t* surface_;
};

bool is_white(const Pixel& p) { return p.r > 0.98 && p.g > 0.98 && p.b > 0.98; }

// The share of pixels in the (2h+1)² block about (x, y) within `tolerance` of `color`.
double share_near(const Picture& picture, int x, int y, int h, const Pixel& color, double tolerance) {
  int near = 0, total = 0;
  for (int dy = -h; dy <= h; ++dy)
    for (int dx = -h; dx <= h; ++dx) {
      const Pixel p = picture.at(x + dx, y + dy);
      ++total;
      if (std::abs(p.r - color.r) < tolerance && std::abs(p.g - color.g) < tolerance && std::abs(p.b - color.b) < tolerance)
        ++near;
    }
  return double(near) / total;
}

std::string temporary_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("molmesh_test_report_" + name)).string();
}

TEST(Report, SurfaceRenderingShowsEachHemisphereInItsColourAndFitsThePicture) {
  const TriangleMesh sphere = geodesic_sphere(Eigen::Vector3d(5, -3, 2), 10.0, 0.8);
  report::FaceCategories categories;
  categories.names = {"west", "east"};
  categories.highlighted = {false, false};
  for (const auto& t : sphere.triangles) {
    const double x = (sphere.vertices[t[0]] + sphere.vertices[t[1]] + sphere.vertices[t[2]]).x() / 3.0;
    categories.face_category.push_back(x < 5.0 ? 0 : 1);
  }
  report::SurfaceView view;  // seen from +z: x to the right, y up
  view.size = 400;
  const std::string path = temporary_path("sphere.png");
  report::write_surface_png(path, sphere, categories, view);
  const Picture picture(path);
  ASSERT_TRUE(picture.ok());
  EXPECT_EQ(picture.height(), 400 + 50);  // the title band above the picture
  EXPECT_GT(picture.width(), 400);        // and the legend beside it

  // The picture's centre, and the sphere's radius in pixels: fitted to 0.46 of the picture's
  // width, 184 px of 400.
  const int cx = 200, cy = 50 + 200;
  const int radius_px = 184;
  const Pixel west = picture.at(cx - radius_px / 2, cy), east = picture.at(cx + radius_px / 2, cy);
  EXPECT_GT(west.b, west.r) << "category 0 is blue";
  EXPECT_GT(east.r, east.b) << "category 1 is orange";
  EXPECT_FALSE(is_white(picture.at(cx, cy - radius_px + 6)));
  EXPECT_FALSE(is_white(picture.at(cx + radius_px - 6, cy)));
  EXPECT_TRUE(is_white(picture.at(cx + radius_px + 6, cy)));
  EXPECT_TRUE(is_white(picture.at(cx, cy + radius_px + 6)));
  EXPECT_TRUE(is_white(picture.at(5, 60)));
  // Lit from the upper left: on the west half, the upper flank is brighter than the lower one.
  const Pixel upper_left = picture.at(cx - 60, cy - 60), lower_left = picture.at(cx - 60, cy + 60);
  EXPECT_GT(upper_left.r + upper_left.g + upper_left.b, 1.1 * (lower_left.r + lower_left.g + lower_left.b));
  std::filesystem::remove(path);
}

TEST(Report, SurfaceFaceCategoriesFollowTheVertexOwnersAndTheActiveSites) {
  TriangleMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
  mesh.triangles = {{0, 1, 2}, {1, 3, 2}};
  Molecule molecule;
  molecule.atoms.resize(2);
  molecule.atoms[0].residue_name = "ASP";
  molecule.atoms[1].residue_name = "LYS";
  const std::vector<std::size_t> owners{0, 1, 1, 1};
  // Two corners of the first triangle belong to the lysine.
  const report::FaceCategories by_class = report::surface_face_categories(mesh, owners, molecule, {});
  ASSERT_EQ(by_class.names.size(), 1u);
  EXPECT_EQ(by_class.names[0], "basic residue");

  molecule.atoms[0].chain = "A";
  molecule.atoms[1].chain = "B";
  const std::vector<std::size_t> split_owners{0, 0, 0, 1};
  const report::FaceCategories by_chain =
      report::surface_face_categories(mesh, split_owners, molecule, {mesh_ids::molecular_surface, mesh_ids::first_active_site});
  ASSERT_EQ(by_chain.names.size(), 2u);
  EXPECT_EQ(by_chain.names[by_chain.face_category[0]], "chain A");
  EXPECT_EQ(by_chain.names[by_chain.face_category[1]], "reactive patch");
  EXPECT_TRUE(by_chain.highlighted[by_chain.face_category[1]]);
}

// Shoelace area of a planar polygon in the plane z = const or y = const (given the two axes).
double polygon_area(const std::vector<Eigen::Vector3d>& points, int axis_a, int axis_b) {
  double twice = 0.0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto& p = points[i];
    const auto& q = points[(i + 1) % points.size()];
    twice += p[axis_a] * q[axis_b] - q[axis_a] * p[axis_b];
  }
  return 0.5 * std::abs(twice);
}

TEST(Report, TetrahedronPlaneSectionsAreTheRightTrianglesAndQuadrilaterals) {
  const std::array<Eigen::Vector3d, 4> corner{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0),
                                              Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(0, 0, 1)};
  const auto triangle = report::tet_plane_section(corner, {{0, 0, 0.25}, {0, 0, 1}});
  ASSERT_EQ(triangle.size(), 3u);
  EXPECT_NEAR(polygon_area(triangle, 0, 1), 0.5 * 0.75 * 0.75, 1e-12);
  EXPECT_TRUE(report::tet_plane_section(corner, {{0, 0, 2}, {0, 0, 1}}).empty());

  // Two corners on each side: a 0.5 x 1 rectangle, in cyclic order (a crossed order has area 0).
  const std::array<Eigen::Vector3d, 4> straddling{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0),
                                                  Eigen::Vector3d(0, 1, 1), Eigen::Vector3d(0, 1, -1)};
  const auto quad = report::tet_plane_section(straddling, {{0, 0.5, 0}, {0, 1, 0}});
  ASSERT_EQ(quad.size(), 4u);
  EXPECT_NEAR(polygon_area(quad, 0, 2), 0.5, 1e-12);
  for (const auto& p : quad) EXPECT_NEAR(p.y(), 0.5, 1e-12);
}

TEST(Report, MeshCutShowsTheMoleculeInsideTheSolventShell) {
  const TriangleMesh inner = geodesic_sphere(Eigen::Vector3d::Zero(), 1.0, 0.3);
  const TriangleMesh outer = geodesic_sphere(Eigen::Vector3d::Zero(), 3.0, 0.6);
  TetgenOptions options;
  options.mesh_interior = true;
  const TetMesh mesh =
      tetgen_volume_mesh(inner, std::vector<int>(inner.triangles.size(), mesh_ids::molecular_surface), outer, options);
  report::CutView view;
  view.panel_size = 500;
  const std::string path = temporary_path("cut.png");
  report::write_mesh_cut_png(path, mesh, {{0, 0, 0.01}, {0, 0, 1}}, view);
  const Picture picture(path);
  ASSERT_TRUE(picture.ok());
  // One panel, 500 px for the disc of radius 1.02 x (the section's extent, about 3 Å), centred
  // at (20 + 250, 50 + 250).
  const int cx = 270, cy = 300;
  const double px_per_A = 250.0 / (1.02 * 3.0);
  const Pixel molecule{0.93, 0.78, 0.55}, solvent{0.67, 0.82, 0.93};
  // Edges are drawn over the fill, so only part of a block shows the region's colour, and
  // none of it the other region's.
  EXPECT_GT(share_near(picture, cx, cy, 6, molecule, 0.05), 0.15);
  EXPECT_EQ(share_near(picture, cx, cy, 6, solvent, 0.05), 0.0);
  const int shell_x = cx + int(2.0 * px_per_A);
  EXPECT_GT(share_near(picture, shell_x, cy, 6, solvent, 0.05), 0.15);
  EXPECT_EQ(share_near(picture, shell_x, cy, 6, molecule, 0.05), 0.0);
  EXPECT_TRUE(is_white(picture.at(cx + int(3.12 * px_per_A), cy + int(0.0 * px_per_A))));
  EXPECT_TRUE(is_white(picture.at(cx + int(2.3 * px_per_A), cy + int(2.3 * px_per_A))));
  std::filesystem::remove(path);
}

TEST(Report, AxisTicksAreRoundAndCoverTheRange) {
  EXPECT_EQ(report::axis_ticks(0.0, 0.93, 5), (std::vector<double>{0.0, 0.2, 0.4, 0.6, 0.8, 1.0}));
  // 11.1 / 5 = 2.2: the nearest round step is 2.
  EXPECT_EQ(report::axis_ticks(-3.2, 7.9, 6), (std::vector<double>{-4, -2, 0, 2, 4, 6, 8}));
  EXPECT_EQ(report::axis_ticks(120.0, 180.0, 7), (std::vector<double>{120, 130, 140, 150, 160, 170, 180}));
  const auto decades = report::log_axis_ticks(3e7, 2e12);
  EXPECT_EQ(decades.size(), 7u);  // 1e7 ... 1e13
  const auto fine = report::log_axis_ticks(5e9, 8e11);
  EXPECT_NE(std::find(fine.begin(), fine.end(), 2e10), fine.end());
  EXPECT_THROW(report::axis_ticks(1.0, 1.0, 5), std::invalid_argument);
}

TEST(Report, PlotsAreWrittenWholeAndBadPathsFailCleanly) {
  report::HistogramPanel panel{"Joe-Liu", "value", 0.0, 1.0, {{"before", {0, 1, 4, 9}}, {"after", {0, 0, 3, 11}}}};
  const std::string histograms = temporary_path("histograms.png");
  report::write_histograms_png(histograms, "quality", {panel, panel, panel});
  const Picture picture(histograms);
  ASSERT_TRUE(picture.ok());
  EXPECT_EQ(picture.width(), 2 * 560);
  EXPECT_EQ(picture.height(), 50 + 2 * 400);
  std::filesystem::remove(histograms);

  report::LinePlot plot{"k", "I (M)", "k", true, {{"k", {0.0, 0.05, 0.15}, {2e12, 4e11, 2e11}}}};
  const std::string line = temporary_path("line.png");
  report::write_line_plot_png(line, plot);
  EXPECT_TRUE(Picture(line).ok());
  std::filesystem::remove(line);
  plot.series[0].y[1] = -1.0;
  EXPECT_THROW(report::write_line_plot_png(line, plot), std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(line));

  EXPECT_THROW(report::write_line_plot_png("/nonexistent-directory/k.png", {"k", "x", "y", false, {{"k", {0, 1}, {1, 2}}}}),
               InputError);
}

}  // namespace
}  // namespace molmesh
