#pragma once
// Active sites: patches of the molecular surface that carry boundary id 10+i (reactive in the
// solver). A site is given as a SPEC string:
//   all                         the whole molecular surface;
//   sphere:x,y,z,r              triangles whose three vertices lie inside the ball (Å);
//   residues:[CHAIN:]N1,N2,...  triangles whose three vertices belong (eq. 10 owner atom) to
//                               atoms of those residue numbers (of that chain, if given);
//                               ranges N1-N2 are allowed.
// A triangle that several sites select belongs to the first of them.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "mesher/molecule/molecule.hpp"
#include "mesher/surface/triangle_mesh.hpp"

namespace molmesh {

struct ActiveSiteSpec {
  enum class Kind { all, sphere, residues };
  Kind kind = Kind::all;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // sphere
  double radius = 0.0;                               // sphere, Å
  bool any_chain = true;                             // residues
  std::string chain;                                 // residues, when !any_chain
  std::vector<int> residues;                         // residues
  std::string text;                                  // as given
};

// Parses a SPEC; throws InputError naming the option, the spec and the expected forms when it
// is malformed.
ActiveSiteSpec parse_active_site(const std::string& spec, const std::string& option = "--active-site");

// Whether a residues SPEC selects `atom` (its residue number, and its chain where one is named).
bool residues_select_atom(const ActiveSiteSpec& spec, const Atom& atom);

// Boundary id of each molecular surface triangle: mesh_ids::molecular_surface, or
// first_active_site + i for the i-th site that selects it. `owners` is each vertex's atom index
// in `molecule` (owning_atoms). Throws InputError when a site selects no triangle.
std::vector<int> mark_active_sites(const TriangleMesh& surface, const std::vector<ActiveSiteSpec>& sites,
                                   const Molecule& molecule, const std::vector<std::size_t>& owners);

}  // namespace molmesh
