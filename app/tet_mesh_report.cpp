#include "tet_mesh_report.hpp"

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <exception>
#include <thread>

#include "mesher/core/mesh_ids.hpp"
#include "mesher/core/parallel.hpp"
#include "mesher/tetmesh/tet_mesh_io.hpp"

namespace molmesh::cli {

namespace {

nlohmann::json histogram_json(const std::vector<std::size_t>& counts, double low, double high) {
  return {{"range", {low, high}}, {"bins", counts.size()}, {"counts", counts}};
}

nlohmann::json checks_json(const TetMeshCheck& c) {
  return {{"ok", c.ok()},
          {"inverted", c.inverted},
          {"degenerate", c.degenerate},
          {"bad_indices", c.bad_indices},
          {"unused_vertices", c.unused_vertices},
          {"faces_in_more_than_two_tetrahedra", c.overused_faces},
          {"untagged_boundary_faces", c.untagged_boundary_faces},
          {"untagged_region_interfaces", c.untagged_interfaces},
          {"multiply_tagged_faces", c.multiply_tagged_faces},
          {"tagged_faces_not_in_mesh", c.stray_tagged_faces},
          {"tagged_faces_inside_a_region", c.tagged_interior_faces},
          {"molecular_surface_closed", c.molecular_surface_closed},
          {"outer_boundary_closed", c.outer_boundary_closed}};
}

}  // namespace

nlohmann::json quality_json(const QualitySummary& q) {
  return {{"min_dihedral_deg", q.min_dihedral_deg},
          {"max_dihedral_deg", q.max_dihedral_deg},
          {"min_joe_liu", q.min_joe_liu},
          {"mean_joe_liu", q.mean_joe_liu},
          {"min_radius_ratio", q.min_radius_ratio},
          {"mean_radius_ratio", q.mean_radius_ratio},
          {"max_edge_ratio", q.max_edge_ratio},
          {"min_volume_A3", q.min_volume},
          {"max_volume_A3", q.max_volume},
          {"inverted", q.inverted},
          {"degenerate", q.degenerate},
          {"histograms",
           {{"joe_liu", histogram_json(q.joe_liu_histogram, 0.0, 1.0)},
            {"radius_ratio", histogram_json(q.radius_ratio_histogram, 0.0, 1.0)},
            {"dihedral_deg", histogram_json(q.dihedral_histogram, 0.0, 180.0)}}}};
}

namespace {

// The section: the checks, then the qualities and summaries; then with_qualities, if set, on a
// mesh that passed the checks. Each pass runs on threads() threads, asked as it starts; the
// results do not depend on them.
VolumeSection measured_section(const TetMesh& mesh, const std::function<int()>& threads,
                               const QualitiesCallback& with_qualities, std::size_t summarized_prefix) {
  const nlohmann::json checks = checks_json(check_tet_mesh(mesh, threads()));
  VolumeSection section;
  section.qualities = mesh_qualities(mesh, summarized_prefix, threads());
  nlohmann::json regions = nlohmann::json::object(), boundaries = nlohmann::json::object();
  for (const auto& [id, region] : region_summaries(mesh))
    regions[region_name(id)] = {{"id", id}, {"tetrahedra", region.tetrahedra}, {"volume_A3", region.volume}};
  for (const auto& [id, boundary] : boundary_summaries(mesh))
    boundaries[mesh_ids::boundary_name(id)] = {{"id", id}, {"faces", boundary.faces}, {"area_A2", boundary.area}};
  section.json = {{"vertices", mesh.vertices.size()},
                  {"tetrahedra", mesh.tets.size()},
                  {"regions", regions},
                  {"boundaries", boundaries},
                  {"quality", quality_json(section.qualities.all)},
                  {"checks", checks}};
  if (with_qualities && bool(checks["ok"])) with_qualities(mesh, section.qualities.fields);
  return section;
}

}  // namespace

VolumeSection volume_section(const TetMesh& mesh, int threads, const std::function<void(const TetMesh&)>& beside,
                             const QualitiesCallback& with_qualities, std::size_t summarized_prefix) {
  if (!beside) return measured_section(mesh, [threads] { return threads; }, with_qualities, summarized_prefix);
  // `beside` keeps the calling thread: a writer's many small allocations then reuse what the
  // earlier stages freed in this thread's heap, where a thread of its own would grow another
  // (4jsv: 2.0 GB peak against 1.6 GB).
  // The measures leave `beside` one of the `threads` while it runs: Gmsh's writer is serial, and
  // as a third runnable thread on two cores it ran a third slower (4jsv: 5.8 s against 3.8 s).
  // The passes that start after it has finished take them all: Gmsh writes a binary .msh in about
  // the time the checks take, and the qualities then run on every thread.
  const int all_threads = resolve_thread_count(threads);
  std::atomic<int> section_threads{std::max(1, all_threads - 1)};
  VolumeSection section;
  std::exception_ptr section_error;
  std::thread thread([&] {
    try {
      section = measured_section(mesh, [&section_threads] { return section_threads.load(); }, with_qualities,
                                 summarized_prefix);
    } catch (...) {
      section_error = std::current_exception();
    }
  });
  try {
    beside(mesh);
  } catch (...) {
    thread.join();
    throw;
  }
  section_threads = all_threads;
  thread.join();
  if (section_error) std::rethrow_exception(section_error);
  return section;
}

void print_volume_summary(const nlohmann::json& volume) {
  std::printf("%zu vertices, %zu tetrahedra\n", std::size_t(volume["vertices"]), std::size_t(volume["tetrahedra"]));
  for (const auto& [name, region] : volume["regions"].items())
    std::printf("  region %-18s %9zu tetrahedra, %.1f Å³\n", name.c_str(), std::size_t(region["tetrahedra"]),
                double(region["volume_A3"]));
  for (const auto& [name, boundary] : volume["boundaries"].items())
    std::printf("  boundary %-16s %9zu faces, %.1f Å²\n", name.c_str(), std::size_t(boundary["faces"]),
                double(boundary["area_A2"]));
  const auto& q = volume["quality"];
  std::printf("  dihedral angles %.2f-%.2f°, Joe-Liu min %.3f mean %.3f, radius ratio min %.3f, %zu inverted\n",
              double(q["min_dihedral_deg"]), double(q["max_dihedral_deg"]), double(q["min_joe_liu"]),
              double(q["mean_joe_liu"]), double(q["min_radius_ratio"]), std::size_t(q["inverted"]));
  std::printf("  checks: %s\n", bool(volume["checks"]["ok"]) ? "conforming, tagged, closed, positively oriented"
                                                               : "FAILED (see checks in the JSON summary)");
}

}  // namespace molmesh::cli
