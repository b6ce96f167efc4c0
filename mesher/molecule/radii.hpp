#pragma once
// Atomic radii for structures that do not carry their own (PDB, mmCIF).
//
// Protein heavy atoms get the ProtOr united-atom radii of Tsai, Taylor, Chothia & Gerstein,
// J. Mol. Biol. 290:253 (1999), chosen by residue and atom name (the radius depends on the
// atom's hybridisation and attached hydrogens, which the name determines). Everything else gets
// the element's van der Waals radius from Bondi, J. Phys. Chem. 68:441 (1964), completed for
// elements Bondi lacks by Mantina et al., J. Phys. Chem. A 113:5806 (2009).

#include <string>

#include "mesher/molecule/molecule.hpp"

namespace molmesh {

// Radius in Å for one atom, from its residue name, atom name and element.
// Throws InputError naming the atom when the element is unknown to every table.
double table_radius(const Atom& atom);

// Sets every atom's radius from the table; records the table in molecule.radii_source.
void assign_table_radii(Molecule& molecule);

// Human-readable name of the table, for reports.
const char* radii_table_name();

}  // namespace molmesh
