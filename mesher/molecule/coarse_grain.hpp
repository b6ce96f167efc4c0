#pragma once
// Coarse-grained representations for large assemblies (the paper's residue level and low
// resolution): one bead per residue, or per run of consecutive residues of a chain.
//
// A bead is the ball with the volume and second moment of its atoms taken as uniform balls:
// with weights w_i = r_i^3 (the atoms' volumes), its centre is c = sum w_i x_i / sum w_i and its
// radius R = sqrt(5/3 M) for M = sum w_i (|x_i - c|^2 + 3/5 r_i^2) / sum w_i, the mean squared
// distance from c over the atoms' volume (a uniform ball of radius R has M = 3/5 R^2). So a
// single atom is its own bead, and a residue packed into a ball becomes that ball. The bead
// carries the residue's total charge, so potentials from the charges keep the net charge and
// the dipole of each residue to first order. Atoms of radius 0 add their charge only.
//
// The Gaussian decay constant must suit the beads, not the atoms: choose it with --probe (C_max
// for that probe, computed on the beads) or set it (the paper's residue level is C = -0.0625 on
// atoms; on beads, C around -0.5 gives a comparable surface).

#include <string>

#include "mesher/molecule/molecule.hpp"

namespace molmesh {

// One bead per `residues_per_bead` consecutive residues of each chain (1: the residue level).
// Residues are runs of atoms with the same chain, residue number, insertion code and residue
// name, in file order. Throws InputError when residues_per_bead < 1 or there are no atoms.
Molecule residue_beads(const Molecule& molecule, int residues_per_bead = 1);

// Parses a --coarse-grain LEVEL (atoms | residues | residues:N) into residues per bead, 0 for
// atoms; throws InputError naming the accepted forms otherwise.
int parse_coarse_grain_level(const std::string& level);

}  // namespace molmesh
