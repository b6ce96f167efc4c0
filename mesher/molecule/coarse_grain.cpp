#include "mesher/molecule/coarse_grain.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <vector>

#include "mesher/core/error.hpp"

namespace molmesh {

namespace {

bool same_residue(const Atom& a, const Atom& b) {
  return a.chain == b.chain && a.residue_number == b.residue_number && a.insertion_code == b.insertion_code &&
         a.residue_name == b.residue_name;
}

// The bead of atoms [begin, end) of `atoms`.
Atom bead_of(const std::vector<Atom>& atoms, std::size_t begin, std::size_t end, int residues) {
  Atom bead = atoms[begin];
  bead.name = "BEAD";
  bead.element.clear();
  bead.hetero = false;
  if (residues > 1) bead.residue_name = "SEG";
  double weight = 0.0, charge = 0.0;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero(), centroid = Eigen::Vector3d::Zero();
  for (std::size_t a = begin; a < end; ++a) {
    const double w = std::pow(atoms[a].radius, 3);
    weight += w;
    centre += w * atoms[a].position;
    centroid += atoms[a].position;
    charge += atoms[a].charge;
  }
  bead.charge = charge;
  if (weight == 0.0) {  // charges only
    bead.position = centroid / double(end - begin);
    bead.radius = 0.0;
    return bead;
  }
  centre /= weight;
  double moment = 0.0;
  for (std::size_t a = begin; a < end; ++a) {
    const double r = atoms[a].radius;
    moment += std::pow(r, 3) * ((atoms[a].position - centre).squaredNorm() + 0.6 * r * r);
  }
  bead.position = centre;
  bead.radius = std::sqrt(5.0 / 3.0 * moment / weight);
  return bead;
}

}  // namespace

Molecule residue_beads(const Molecule& molecule, int residues_per_bead) {
  if (residues_per_bead < 1) throw InputError("a bead needs at least one residue");
  if (molecule.atoms.empty()) throw InputError("the structure has no atoms to coarse-grain");
  Molecule beads;
  beads.source = molecule.source;
  beads.has_charges = molecule.has_charges;
  beads.radii_source = molecule.radii_source + ", as beads of " + std::to_string(residues_per_bead) +
                       (residues_per_bead == 1 ? " residue" : " residues") + " (balls of the same second moment)";
  const std::vector<Atom>& atoms = molecule.atoms;
  std::size_t begin = 0;
  while (begin < atoms.size()) {
    std::size_t end = begin;
    int residues = 0;
    while (end < atoms.size() && atoms[end].chain == atoms[begin].chain) {
      if (end == begin || !same_residue(atoms[end], atoms[end - 1])) {
        if (residues == residues_per_bead) break;
        ++residues;
      }
      ++end;
    }
    beads.atoms.push_back(bead_of(atoms, begin, end, residues));
    beads.atoms.back().serial = int(beads.atoms.size());
    begin = end;
  }
  return beads;
}

int parse_coarse_grain_level(const std::string& level) {
  const char* const forms = "expected atoms, residues or residues:N (N consecutive residues per bead)";
  if (level == "atoms") return 0;
  if (level == "residues") return 1;
  const std::string prefix = "residues:";
  if (level.compare(0, prefix.size(), prefix) == 0) {
    const std::string count = level.substr(prefix.size());
    char* end = nullptr;
    errno = 0;
    const long n = std::strtol(count.c_str(), &end, 10);
    if (!count.empty() && end == count.c_str() + count.size() && errno == 0 && n >= 1 && n <= 100000) return int(n);
  }
  throw InputError("coarse-grain level '" + level + "': " + forms);
}

}  // namespace molmesh
