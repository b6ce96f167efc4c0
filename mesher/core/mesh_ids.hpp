#pragma once
// Boundary and region ids: the contract between the mesher's output, the solver and users
// (Gmsh physical tags, read by deal.II as boundary_id and material_id).

#include <string>

namespace molmesh::mesh_ids {

// Boundary ids (physical surfaces).
inline constexpr int molecular_surface = 1;  // reflective
inline constexpr int outer_boundary = 2;     // bulk
inline constexpr int first_active_site = 10; // active_site_i is 10 + i

// Region ids (physical volumes).
inline constexpr int solvent = 1;
inline constexpr int molecule = 2;

inline bool is_active_site(int id) { return id >= first_active_site; }

// "molecular_surface", "outer_boundary", "active_site_3", or "boundary_<id>" for others.
inline std::string boundary_name(int id) {
  if (id == molecular_surface) return "molecular_surface";
  if (id == outer_boundary) return "outer_boundary";
  if (is_active_site(id)) return "active_site_" + std::to_string(id - first_active_site);
  return "boundary_" + std::to_string(id);
}

}  // namespace molmesh::mesh_ids
