#pragma once
// A biomolecular structure as the mesher and solver see it: atoms with position, radius and
// charge, plus the labels (name, residue, chain) that surface colouring, atom selections and
// reports need. Lengths in Å, charges in e.

#include <Eigen/Core>
#include <string>
#include <vector>

namespace molmesh {

struct Atom {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // Å
  double radius = 0.0;  // Å; 0 is allowed (PQR hydrogens) and means "charge without volume"
  double charge = 0.0;  // e
  std::string element;  // upper case, e.g. "C", "ZN"; "" when unknown
  std::string name;     // atom name, e.g. "CA"
  std::string residue_name;
  int residue_number = 0;
  char insertion_code = ' ';
  std::string chain;  // "" when the file gives none (APBS-style PQR)
  int serial = 0;
  bool hetero = false;  // HETATM record
};

struct Molecule {
  std::vector<Atom> atoms;
  std::string source;        // file it was read from
  bool has_charges = false;  // true for PQR input
  std::string radii_source;  // where the radii came from (the file itself or a named table)
};

// True for water residue names (HOH, WAT, H2O, DOD, TIP3, SOL, ...).
bool is_water_residue(const std::string& residue_name);

// True for hydrogen and deuterium.
bool is_hydrogen(const Atom& atom);

// Indices of the atoms with positive radius: the ones that take part in volume models (radius-0
// atoms carry charge only). Throws InputError when there are none.
std::vector<std::size_t> atoms_with_volume(const Molecule& molecule);

// "atom 12 'CA' in residue ALA 5A of chain B", for error messages.
std::string describe_atom(const Atom& atom);

}  // namespace molmesh
