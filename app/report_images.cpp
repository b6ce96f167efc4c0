#include "report_images.hpp"

#include <Eigen/Geometry>
#include <cstdio>
#include <filesystem>

#include "mesher/core/mesh_ids.hpp"
#include "report/mesh_cut_image.hpp"
#include "report/plots.hpp"
#include "report/surface_image.hpp"

namespace molmesh::cli {

namespace {

// Unit direction from `center` to the area-weighted centroid of the active-site triangles, or +z
// when there are none or they surround the centre (the whole surface as one patch).
Eigen::Vector3d reactive_patch_direction(const TriangleMesh& surface, const std::vector<int>& face_ids,
                                         const Eigen::Vector3d& center, double circumradius) {
  Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
  double area = 0.0;
  for (std::size_t f = 0; f < surface.triangles.size(); ++f) {
    if (!mesh_ids::is_active_site(face_ids.at(f))) continue;
    const auto& t = surface.triangles[f];
    const Eigen::Vector3d &a = surface.vertices[t[0]], &b = surface.vertices[t[1]], &c = surface.vertices[t[2]];
    const double triangle_area = 0.5 * (b - a).cross(c - a).norm();
    weighted += triangle_area * (a + b + c) / 3.0;
    area += triangle_area;
  }
  if (area <= 0.0) return Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d offset = weighted / area - center;
  return offset.norm() > 0.1 * circumradius ? offset.normalized() : Eigen::Vector3d::UnitZ();
}

std::vector<double> as_doubles(const std::vector<std::size_t>& counts) { return {counts.begin(), counts.end()}; }

// One panel: before and after, or only the final state when nothing changed it.
report::HistogramPanel before_after_panel(const std::string& title, const std::string& x_label, double low,
                                          double high, const std::vector<std::size_t>* before,
                                          const std::vector<std::size_t>& after, const std::string& stage) {
  report::HistogramPanel panel{title, x_label, low, high, {}};
  if (before) panel.series.push_back({"before " + stage, as_doubles(*before)});
  panel.series.push_back({before ? "after " + stage : "final", as_doubles(after)});
  return panel;
}

std::vector<report::HistogramPanel> quality_panels(const SurfaceResult& surface, const VolumeResult& volume) {
  const SurfaceFlowStatistics& flow = surface.flow;
  const bool flowed = flow.steps > 0;
  const QualitySummary& final_quality = volume.qualities.all;
  const QualitySummary* before = volume.quality_before_improvement ? &*volume.quality_before_improvement : nullptr;
  std::vector<report::HistogramPanel> panels;
  panels.push_back(before_after_panel("surface triangles: aspect ratio", "2 r_in / r_circ", 0.0, 1.0,
                                      flowed ? &flow.aspect_before.histogram : nullptr, flow.aspect_after.histogram,
                                      "flow"));
  panels.push_back(before_after_panel("tetrahedra: Joe-Liu parameter", "Joe-Liu", 0.0, 1.0,
                                      before ? &before->joe_liu_histogram : nullptr, final_quality.joe_liu_histogram,
                                      "improvement"));
  panels.push_back(before_after_panel("tetrahedra: radius ratio", "3 r_in / r_circ", 0.0, 1.0,
                                      before ? &before->radius_ratio_histogram : nullptr,
                                      final_quality.radius_ratio_histogram, "improvement"));
  panels.push_back(before_after_panel("tetrahedra: dihedral angles", "degrees", 0.0, 180.0,
                                      before ? &before->dihedral_histogram : nullptr, final_quality.dihedral_histogram,
                                      "improvement"));
  return panels;
}

}  // namespace

std::string structure_name(const Molecule& molecule) {
  std::string name;
  const std::string separator = " + ";
  std::size_t start = 0;
  while (start <= molecule.source.size()) {
    const std::size_t end = std::min(molecule.source.find(separator, start), molecule.source.size());
    name += (name.empty() ? "" : separator) +
            std::filesystem::path(molecule.source.substr(start, end - start)).filename().string();
    start = end + separator.size();
  }
  return name;
}

std::vector<std::string> write_mesh_images(const std::string& prefix, const Molecule& molecule,
                                           const SurfaceResult& surface, const VolumeResult& volume) {
  const Eigen::Vector3d view =
      reactive_patch_direction(surface.mesh, volume.surface_face_ids, volume.center, volume.circumradius);
  std::vector<std::string> written;

  report::SurfaceView surface_view;
  surface_view.toward_viewer = view;
  char title[256];
  std::snprintf(title, sizeof title, "%s: molecular surface, %zu triangles", structure_name(molecule).c_str(),
                surface.mesh.triangles.size());
  surface_view.title = title;
  const std::string surface_path = prefix + "_surface.png";
  report::write_surface_png(
      surface_path, surface.mesh,
      report::surface_face_categories(surface.mesh, surface.owners, molecule, volume.surface_face_ids), surface_view);
  written.push_back(surface_path);

  // The plane through the centre containing the viewing direction.
  const Eigen::Vector3d helper = std::abs(view.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  const report::CutPlane plane{volume.center, view.cross(helper).normalized()};
  report::CutView cut_view;
  cut_view.zoom_radius = 1.3 * volume.circumradius;
  std::snprintf(title, sizeof title, "%s: cut through the volume mesh (%zu tetrahedra)",
                structure_name(molecule).c_str(), volume.mesh.tets.size());
  cut_view.title = title;
  const std::string cut_path = prefix + "_mesh_cut.png";
  report::write_mesh_cut_png(cut_path, volume.mesh, plane, cut_view);
  written.push_back(cut_path);

  std::snprintf(title, sizeof title, "%s: mesh quality (meshing paper, Fig. 13)", structure_name(molecule).c_str());
  const std::string quality_path = prefix + "_quality.png";
  report::write_histograms_png(quality_path, title, quality_panels(surface, volume));
  written.push_back(quality_path);
  return written;
}

std::string write_rate_plot(const std::string& prefix, const std::string& title, const std::vector<RatePoint>& rates,
                            double uncharged) {
  report::LinePlot plot;
  plot.title = title;
  plot.x_label = "ionic strength (M)";
  plot.y_label = "k (M^-1 min^-1)";
  plot.log_y = true;
  report::LineSeries with_potential{"with the potential", {}, {}};
  for (const RatePoint& point : rates) {
    with_potential.x.push_back(point.ionic_strength_M);
    with_potential.y.push_back(point.rate_per_M_per_min);
  }
  plot.series.push_back(with_potential);
  if (uncharged > 0.0) {
    report::LineSeries reference{"no potential", {}, {}};
    for (const RatePoint& point : rates) {
      reference.x.push_back(point.ionic_strength_M);
      reference.y.push_back(uncharged);
    }
    plot.series.push_back(reference);
  }
  const std::string path = prefix + "_rates.png";
  report::write_line_plot_png(path, plot);
  return path;
}

}  // namespace molmesh::cli
