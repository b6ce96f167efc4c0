// Residue beads: balls of the same volume-weighted second moment as their atoms, against closed
// forms (a single atom, two atoms, a residue packed into a ball), the grouping of residues, and
// the charge and residue count of a real protein.

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <tuple>

#include "mesher/core/error.hpp"
#include "mesher/molecule/coarse_grain.hpp"
#include "mesher/molecule/read_structure.hpp"
#include "synthetic_molecules.hpp"
#include "test_data.hpp"

namespace molmesh {
namespace {

using testing::make_atom;

Atom residue_atom(double x, double y, double z, double radius, int residue, const std::string& chain = "A",
                  double charge = 0.0) {
  Atom atom = make_atom(x, y, z, radius, charge);
  atom.residue_number = residue;
  atom.residue_name = "ALA";
  atom.chain = chain;
  return atom;
}

TEST(CoarseGrain, SingleAtomIsItsOwnBead) {
  Molecule molecule;
  molecule.atoms = {residue_atom(1, 2, 3, 1.7, 5, "A", -0.4)};
  const Molecule beads = residue_beads(molecule);
  ASSERT_EQ(beads.atoms.size(), 1u);
  EXPECT_NEAR((beads.atoms[0].position - Eigen::Vector3d(1, 2, 3)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(beads.atoms[0].radius, 1.7, 1e-12);
  EXPECT_DOUBLE_EQ(beads.atoms[0].charge, -0.4);
  EXPECT_EQ(beads.atoms[0].residue_number, 5);
}

TEST(CoarseGrain, TwoAtomsGiveTheBallOfTheirSecondMoment) {
  const double r = 1.5, d = 3.0;
  Molecule molecule;
  molecule.atoms = {residue_atom(0, 0, 0, r, 1, "A", 0.5), residue_atom(d, 0, 0, r, 1, "A", -1.5),
                    residue_atom(1, 1, 1, 0.0, 1, "A", 0.25)};  // a charge without volume
  const Molecule beads = residue_beads(molecule);
  ASSERT_EQ(beads.atoms.size(), 1u);
  EXPECT_NEAR((beads.atoms[0].position - Eigen::Vector3d(d / 2, 0, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(beads.atoms[0].radius, std::sqrt(5.0 / 3.0 * (d * d / 4 + 0.6 * r * r)), 1e-12);
  EXPECT_DOUBLE_EQ(beads.atoms[0].charge, -0.75);
}

// Small atoms filling a ball of radius 5 on a cubic lattice: the bead is that ball.
TEST(CoarseGrain, ResiduePackedIntoABallBecomesThatBall) {
  const double ball = 5.0, step = 0.25;
  const Eigen::Vector3d centre(10, -3, 2);
  Molecule molecule;
  for (double x = -ball; x <= ball; x += step)
    for (double y = -ball; y <= ball; y += step)
      for (double z = -ball; z <= ball; z += step)
        if (x * x + y * y + z * z <= ball * ball)
          molecule.atoms.push_back(residue_atom(centre.x() + x, centre.y() + y, centre.z() + z, 0.1, 7));
  const Molecule beads = residue_beads(molecule);
  ASSERT_EQ(beads.atoms.size(), 1u);
  EXPECT_NEAR((beads.atoms[0].position - centre).norm(), 0.0, 1e-9);
  EXPECT_NEAR(beads.atoms[0].radius / ball, 1.0, 0.02);
}

TEST(CoarseGrain, GroupsConsecutiveResiduesWithinAChain) {
  Molecule molecule;
  for (int residue = 1; residue <= 5; ++residue)
    for (int k = 0; k < 3; ++k) molecule.atoms.push_back(residue_atom(residue * 3.8, k, 0, 1.6, residue, "A", 0.1));
  for (int residue = 1; residue <= 2; ++residue) molecule.atoms.push_back(residue_atom(0, 20 + residue, 0, 1.6, residue, "B"));
  EXPECT_EQ(residue_beads(molecule, 1).atoms.size(), 7u);
  const Molecule pairs = residue_beads(molecule, 2);
  ASSERT_EQ(pairs.atoms.size(), 4u);  // A: 1-2, 3-4, 5; B: 1-2
  EXPECT_EQ(pairs.atoms[2].residue_number, 5);
  EXPECT_EQ(pairs.atoms[3].chain, "B");
  EXPECT_NEAR(pairs.atoms[0].charge, 0.6, 1e-12);
  EXPECT_THROW(residue_beads(molecule, 0), InputError);
  EXPECT_THROW(residue_beads(Molecule{}), InputError);
}

TEST(CoarseGrain, LevelsParseOrAreRefused) {
  EXPECT_EQ(parse_coarse_grain_level("atoms"), 0);
  EXPECT_EQ(parse_coarse_grain_level("residues"), 1);
  EXPECT_EQ(parse_coarse_grain_level("residues:8"), 8);
  for (const char* bad : {"residue", "residues:", "residues:0", "residues:x", "residues:-2", "beads"})
    EXPECT_THROW(parse_coarse_grain_level(bad), InputError) << bad;
}

// mAChE: one bead per residue, the net charge kept.
TEST(CoarseGrain, MacheHasOneBeadPerResidueAndKeepsItsCharge) {
  const std::string path = testing::structure_path("mache.pqr");
  MOLMESH_REQUIRE_FILE(path, "mache.pqr");
  const Molecule molecule = read_structure(path);
  // Residues as the file lists them: runs of atoms with one chain, number, insertion code and name.
  std::set<std::tuple<std::string, int, char>> numbers;
  std::size_t runs = 0;
  double charge = 0.0;
  for (std::size_t a = 0; a < molecule.atoms.size(); ++a) {
    const Atom& atom = molecule.atoms[a];
    numbers.insert({atom.chain, atom.residue_number, atom.insertion_code});
    const Atom* previous = a > 0 ? &molecule.atoms[a - 1] : nullptr;
    if (!previous || previous->chain != atom.chain || previous->residue_number != atom.residue_number ||
        previous->insertion_code != atom.insertion_code || previous->residue_name != atom.residue_name)
      ++runs;
    charge += atom.charge;
  }
  const Molecule beads = residue_beads(molecule);
  double bead_charge = 0.0, largest = 0.0;
  for (const Atom& bead : beads.atoms) {
    bead_charge += bead.charge;
    largest = std::max(largest, bead.radius);
  }
  std::printf("mache: %zu atoms, %zu residue numbers in %zu runs, %zu beads (largest radius %.2f Å), charge %.3f e\n",
              molecule.atoms.size(), numbers.size(), runs, beads.atoms.size(), largest, bead_charge);
  EXPECT_EQ(beads.atoms.size(), runs);
  EXPECT_LE(numbers.size(), runs);
  EXPECT_NEAR(bead_charge, charge, 1e-9);
  // The largest residue, arginine or tryptophan, spans some 8 Å.
  EXPECT_GT(largest, 3.0);
  EXPECT_LT(largest, 6.0);
}

}  // namespace
}  // namespace molmesh
