#include "report/mesh_cut_image.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "mesher/core/mesh_ids.hpp"
#include "mesher/tetmesh/tet_mesh_io.hpp"
#include "report/cairo_canvas.hpp"

namespace molmesh::report {

namespace {

Color region_color(int region) {
  if (region == mesh_ids::solvent) return {0.67, 0.82, 0.93};
  if (region == mesh_ids::molecule) return {0.93, 0.78, 0.55};
  return category_color(std::size_t(region));
}

struct PlaneFrame {  // orthonormal in-plane axes
  Eigen::Vector3d u, v;
};

PlaneFrame plane_frame(const Eigen::Vector3d& normal) {
  const Eigen::Vector3d n = normal.normalized();
  const Eigen::Vector3d helper = std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d u = helper.cross(n).normalized();
  return {u, n.cross(u)};
}

struct Section {
  std::vector<Eigen::Vector2d> points;  // in-plane coordinates about plane.point, Å
  int region = 0;
};

std::vector<Section> mesh_sections(const TetMesh& mesh, const CutPlane& plane, const PlaneFrame& frame) {
  std::vector<Section> sections;
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    const auto& tet = mesh.tets[t];
    const std::array<Eigen::Vector3d, 4> corners{mesh.vertices[tet[0]], mesh.vertices[tet[1]], mesh.vertices[tet[2]],
                                                  mesh.vertices[tet[3]]};
    const std::vector<Eigen::Vector3d> points = tet_plane_section(corners, plane);
    if (points.empty()) continue;
    Section section;
    section.region = mesh.tet_regions[t];
    for (const auto& p : points) section.points.emplace_back((p - plane.point).dot(frame.u), (p - plane.point).dot(frame.v));
    sections.push_back(std::move(section));
  }
  return sections;
}

// One square panel at (left, top) showing the disc of `radius` Å about the plane's point.
void draw_panel(const Canvas& canvas, const std::vector<Section>& sections, double left, double top, double size,
                double radius, const std::string& caption) {
  cairo_t* cr = canvas.context();
  cairo_save(cr);
  cairo_rectangle(cr, left, top, size, size);
  cairo_clip(cr);
  const double scale = 0.5 * size / radius;
  const double cx = left + 0.5 * size, cy = top + 0.5 * size;
  const double line_width = std::clamp(0.02 * scale, 0.15, 0.8);
  for (const Section& section : sections) {
    cairo_move_to(cr, cx + scale * section.points[0].x(), cy - scale * section.points[0].y());
    for (std::size_t i = 1; i < section.points.size(); ++i)
      cairo_line_to(cr, cx + scale * section.points[i].x(), cy - scale * section.points[i].y());
    cairo_close_path(cr);
    canvas.set_color(region_color(section.region));
    cairo_fill_preserve(cr);
    cairo_set_source_rgba(cr, 0.15, 0.15, 0.2, 0.7);
    cairo_set_line_width(cr, line_width);
    cairo_stroke(cr);
  }
  cairo_restore(cr);
  canvas.set_color(ink_color);
  cairo_set_line_width(cr, 1.0);
  cairo_rectangle(cr, left, top, size, size);
  cairo_stroke(cr);
  canvas.text(caption, left + 0.5 * size, top + size + 12, 15, 0.5, 0.0);
}

}  // namespace

std::vector<Eigen::Vector3d> tet_plane_section(const std::array<Eigen::Vector3d, 4>& corners, const CutPlane& plane) {
  std::array<double, 4> distance{};
  int positive = 0;
  for (int i = 0; i < 4; ++i) {
    distance[i] = (corners[i] - plane.point).dot(plane.normal);
    if (distance[i] >= 0.0) ++positive;
  }
  if (positive == 0 || positive == 4) return {};
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) {
      if ((distance[i] >= 0.0) == (distance[j] >= 0.0)) continue;
      const double s = distance[i] / (distance[i] - distance[j]);
      points.push_back(corners[i] + s * (corners[j] - corners[i]));
    }
  // Four points come from a quadrilateral section: order them around their centroid.
  if (points.size() == 4) {
    const PlaneFrame frame = plane_frame(plane.normal);
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const auto& p : points) centroid += 0.25 * p;
    std::sort(points.begin(), points.end(), [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
      return std::atan2((a - centroid).dot(frame.v), (a - centroid).dot(frame.u)) <
             std::atan2((b - centroid).dot(frame.v), (b - centroid).dot(frame.u));
    });
  }
  return points;
}

void write_mesh_cut_png(const std::string& path, const TetMesh& mesh, const CutPlane& plane, const CutView& view) {
  const CutPlane unit_plane{plane.point, plane.normal.normalized()};
  const PlaneFrame frame = plane_frame(unit_plane.normal);
  const std::vector<Section> sections = mesh_sections(mesh, unit_plane, frame);
  double domain_radius = 0.0;
  for (const Section& section : sections)
    for (const auto& p : section.points) domain_radius = std::max(domain_radius, p.norm());
  domain_radius = domain_radius > 0.0 ? 1.02 * domain_radius : 1.0;

  const bool zoom = view.zoom_radius > 0.0 && view.zoom_radius < domain_radius;
  const int panels = zoom ? 2 : 1;
  constexpr int margin = 20, title_height = 50, caption_height = 40, legend_height = 40;
  const double size = view.panel_size;
  const Canvas canvas(int(panels * size + (panels + 1) * margin),
                      int(title_height + size + caption_height + legend_height));
  canvas.set_color(ink_color);
  canvas.text(view.title, margin, 25, 20, 0.0, 0.5);
  char caption[128];
  std::snprintf(caption, sizeof caption, "whole domain, radius %.0f \xc3\x85, %zu cut tetrahedra", domain_radius,
                sections.size());
  draw_panel(canvas, sections, margin, title_height, size, domain_radius, caption);
  if (zoom) {
    std::snprintf(caption, sizeof caption, "zoom: radius %.0f \xc3\x85 about the centre", view.zoom_radius);
    draw_panel(canvas, sections, 2 * margin + size, title_height, size, view.zoom_radius, caption);
  }

  std::map<int, bool> regions;
  for (const int region : mesh.tet_regions) regions[region] = true;
  double x = margin;
  const double y = title_height + size + caption_height + 10;
  for (const auto& [region, present] : regions) {
    canvas.set_color(region_color(region));
    cairo_rectangle(canvas.context(), x, y, 20, 20);
    cairo_fill(canvas.context());
    canvas.set_color(ink_color);
    const std::string name = region_name(region);
    canvas.text(name, x + 28, y + 10, 16, 0.0, 0.5);
    x += 60 + 10.0 * double(name.size());
  }
  canvas.write_png(path);
}

}  // namespace molmesh::report
