#include "shell_meshes.hpp"

#include <gmsh.h>

#include <cmath>
#include <string>

#include "mesher/core/gmsh_session.hpp"
#include "mesher/core/mesh_ids.hpp"

namespace molmesh::testing {

namespace {

double bounding_box_width(int dim, int tag) {
  double x0, y0, z0, x1, y1, z1;
  gmsh::model::getBoundingBox(dim, tag, x0, y0, z0, x1, y1, z1);
  return x1 - x0;
}

// Edge lengths growing linearly with the distance from the centre, from the inner to the outer size.
void set_radial_size_field(const ShellMesh& shell) {
  const int field = gmsh::model::mesh::field::add("MathEval");
  const std::string slope = std::to_string((shell.outer_size - shell.inner_size) /
                                           (shell.outer_radius - shell.inner_radius));
  gmsh::model::mesh::field::setString(field, "F", std::to_string(shell.inner_size) + " + " + slope +
                                                      " * (Sqrt(x*x + y*y + z*z) - " +
                                                      std::to_string(shell.inner_radius) + ")");
  gmsh::model::mesh::field::setAsBackgroundMesh(field);
  gmsh::option::setNumber("Mesh.MeshSizeFromPoints", 0);
  gmsh::option::setNumber("Mesh.MeshSizeFromCurvature", 0);
  gmsh::option::setNumber("Mesh.MeshSizeExtendFromBoundary", 0);
}

// The shell with its inner sphere cut into a cap z > h and the rest by slicing the whole shell
// with the plane z = h (h = shell.cut_height); both parts of the solvent are physical volume 1.
std::string write_hemispheres_shell(const std::string& path, const ShellMesh& shell, int solvent, int core) {
  gmsh::model::occ::remove({{3, core}}, false);
  const double size = 4.0 * shell.outer_radius;
  const double h = shell.cut_height;
  const int plane = gmsh::model::occ::addRectangle(-size / 2, -size / 2, h, size, size);
  gmsh::vectorpair pieces;
  std::vector<gmsh::vectorpair> map;
  gmsh::model::occ::fragment({{3, solvent}}, {{2, plane}}, pieces, map);
  gmsh::model::occ::synchronize();
  std::vector<int> volumes;
  for (const auto& [dim, tag] : pieces)
    if (dim == 3) volumes.push_back(tag);
  gmsh::model::addPhysicalGroup(3, volumes, mesh_ids::solvent);
  gmsh::vectorpair surfaces;
  gmsh::model::getEntities(surfaces, 2);
  std::vector<int> upper, lower, outer;
  for (const auto& [dim, tag] : surfaces) {
    double x0, y0, z0, x1, y1, z1;
    gmsh::model::getBoundingBox(dim, tag, x0, y0, z0, x1, y1, z1);
    const double radius = std::max(x1, -x0);
    if (std::abs(z1 - z0) < 1e-6) continue;  // the cutting plane: inside the solvent
    if (radius > shell.inner_radius * 1.5) outer.push_back(tag);
    else (z0 > h - 1e-6 ? upper : lower).push_back(tag);
  }
  gmsh::model::addPhysicalGroup(2, upper, shell.upper_hemisphere_id);
  gmsh::model::addPhysicalGroup(2, lower, shell.inner_id);
  gmsh::model::addPhysicalGroup(2, outer, mesh_ids::outer_boundary);
  set_radial_size_field(shell);
  gmsh::option::setNumber("Mesh.MshFileVersion", 4.1);
  gmsh::model::mesh::generate(3);
  gmsh::write(path);
  return path;
}

}  // namespace

std::string write_shell_mesh(const std::string& path, const ShellMesh& shell) {
  const GmshSession session;
  gmsh::model::add("shell");
  const int outer_ball = gmsh::model::occ::addSphere(0, 0, 0, shell.outer_radius);
  const int inner_ball = gmsh::model::occ::addSphere(0, 0, 0, shell.inner_radius);
  gmsh::vectorpair pieces;
  std::vector<gmsh::vectorpair> map;
  gmsh::model::occ::fragment({{3, outer_ball}}, {{3, inner_ball}}, pieces, map);
  gmsh::model::occ::synchronize();

  const double split = shell.inner_radius + 0.5 * (shell.outer_radius - shell.inner_radius);
  int solvent = -1, core = -1;
  for (const auto& [dim, tag] : pieces) (bounding_box_width(dim, tag) > 2.0 * split ? solvent : core) = tag;
  gmsh::vectorpair boundary;
  gmsh::model::getBoundary({{3, solvent}}, boundary, false, false, false);
  int inner = -1, outer = -1;
  for (const auto& [dim, tag] : boundary)
    (bounding_box_width(dim, std::abs(tag)) > 2.0 * split ? outer : inner) = std::abs(tag);

  if (shell.upper_hemisphere_id != 0) return write_hemispheres_shell(path, shell, solvent, core);
  if (shell.tag_solvent) gmsh::model::addPhysicalGroup(3, {solvent}, mesh_ids::solvent);
  if (shell.with_molecule) gmsh::model::addPhysicalGroup(3, {core}, mesh_ids::molecule);
  gmsh::model::addPhysicalGroup(2, {inner}, shell.inner_id);
  gmsh::model::addPhysicalGroup(2, {outer}, mesh_ids::outer_boundary);
  if (!shell.with_molecule) {
    gmsh::model::occ::remove({{3, core}}, false);
    gmsh::model::occ::synchronize();
  }

  set_radial_size_field(shell);
  gmsh::option::setNumber("Mesh.MshFileVersion", 4.1);
  gmsh::model::mesh::generate(3);
  gmsh::write(path);
  return path;
}

std::string write_sealed_cavity_mesh(const std::string& path, int cavity_id, int surface_id) {
  const GmshSession session;
  gmsh::model::add("sealed_cavity");
  const int outer = gmsh::model::occ::addSphere(0, 0, 0, 4.0);
  const int middle = gmsh::model::occ::addSphere(0, 0, 0, 2.0);
  const int inner = gmsh::model::occ::addSphere(0, 0, 0, 1.0);
  gmsh::vectorpair pieces;
  std::vector<gmsh::vectorpair> map;
  gmsh::model::occ::fragment({{3, outer}}, {{3, middle}, {3, inner}}, pieces, map);
  gmsh::model::occ::synchronize();
  std::vector<int> solvent;
  int molecule = -1;
  for (const auto& [dim, tag] : pieces) {
    const double width = bounding_box_width(dim, tag);
    if (width > 5.0 || width < 2.5) solvent.push_back(tag);  // outside r = 2, or the cavity r < 1
    else molecule = tag;
  }
  gmsh::model::addPhysicalGroup(3, solvent, mesh_ids::solvent);
  gmsh::model::addPhysicalGroup(3, {molecule}, mesh_ids::molecule);
  gmsh::vectorpair surfaces;
  gmsh::model::getBoundary({{3, molecule}}, surfaces, false, false, false);
  for (const auto& [dim, tag] : surfaces)
    gmsh::model::addPhysicalGroup(2, {std::abs(tag)}, bounding_box_width(dim, std::abs(tag)) > 3.0 ? surface_id : cavity_id);
  gmsh::vectorpair all_surfaces;
  gmsh::model::getEntities(all_surfaces, 2);
  for (const auto& [dim, tag] : all_surfaces)
    if (bounding_box_width(dim, tag) > 7.0) gmsh::model::addPhysicalGroup(2, {tag}, mesh_ids::outer_boundary);
  gmsh::option::setNumber("Mesh.MeshSizeMax", 0.3);
  gmsh::option::setNumber("Mesh.MshFileVersion", 4.1);
  gmsh::model::mesh::generate(3);
  gmsh::write(path);
  return path;
}

}  // namespace molmesh::testing
