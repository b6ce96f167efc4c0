#pragma once
// Small molecules built in code, for tests whose expected values come from closed forms.

#include <random>

#include "mesher/molecule/molecule.hpp"

namespace molmesh::testing {

inline Atom make_atom(double x, double y, double z, double radius, double charge = 0.0) {
  Atom atom;
  atom.position = Eigen::Vector3d(x, y, z);
  atom.radius = radius;
  atom.charge = charge;
  atom.element = "C";
  atom.name = "C";
  atom.residue_name = "UNK";
  return atom;
}

inline Molecule molecule_of(std::vector<Atom> atoms) {
  Molecule molecule;
  molecule.atoms = std::move(atoms);
  for (std::size_t n = 0; n < molecule.atoms.size(); ++n) molecule.atoms[n].serial = int(n + 1);
  molecule.source = "synthetic";
  return molecule;
}

// Random atoms at protein-like density (about one heavy atom per 20 Å^3) in a ball, with radii
// 1.4-2.0 Å, from a fixed seed.
inline Molecule random_globule(std::size_t count, unsigned seed = 7) {
  std::mt19937 random(seed);
  const double ball_radius = std::cbrt(20.0 * double(count) * 3.0 / (4.0 * M_PI));
  std::uniform_real_distribution<double> coordinate(-ball_radius, ball_radius), radius(1.4, 2.0);
  std::vector<Atom> atoms;
  while (atoms.size() < count) {
    const Eigen::Vector3d p(coordinate(random), coordinate(random), coordinate(random));
    if (p.norm() <= ball_radius) atoms.push_back(make_atom(p.x(), p.y(), p.z(), radius(random)));
  }
  return molecule_of(std::move(atoms));
}

}  // namespace molmesh::testing
