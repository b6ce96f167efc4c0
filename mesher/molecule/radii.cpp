// Radii by table, in two layers: ProtOr for the heavy atoms of the standard amino acids, the
// element's van der Waals radius for everything else.
//
// ProtOr radii are united-atom radii: they already include the volume of the hydrogens attached
// to the heavy atom. Explicit hydrogens in a PDB file therefore fall through to Bondi's 1.20 Å
// and add some volume twice; drop them (ReadOptions::drop_hydrogens) for a pure ProtOr surface.
//
// Bondi (1964) tabulates most elements that occur in biomolecules. For the main-group elements
// Bondi lacks, Mantina et al. (2009) give radii fitted to be consistent with Bondi's. Neither
// covers most transition metals, lanthanides and actinides: those get fallback_metal_radius.

#include "mesher/molecule/radii.hpp"

#include <gemmi/elem.hpp>
#include <optional>
#include <string_view>

#include "mesher/core/error.hpp"

namespace molmesh {

namespace {

// ProtOr atom types (Tsai et al. 1999, table 2): CnHm is a carbon with n bonded neighbours,
// m of them hydrogens. Nitrogens share one radius, as do the sulfurs.
namespace protor {
constexpr double C3H0 = 1.61;  // sp2 carbon without hydrogen: carbonyl, substituted ring atom
constexpr double C3H1 = 1.76;  // aromatic CH
constexpr double C4Hn = 1.88;  // sp3 carbon, CH, CH2 or CH3
constexpr double N = 1.64;     // N3H0, N3H1, N3H2, N4H3
constexpr double O1H0 = 1.42;  // carbonyl and carboxyl oxygen
constexpr double O2H1 = 1.46;  // hydroxyl oxygen
constexpr double S = 1.77;     // S2H0, S2H1
}  // namespace protor

struct NamedAtomRadius {
  std::string_view residue;
  std::string_view atom;
  double radius;
};

// The tables below are laid out by hand, grouped as the chemistry groups them.
// clang-format off

// Backbone atoms, the same in every amino acid. CA and N match the element defaults below but
// are listed so that the backbone reads as a whole.
constexpr NamedAtomRadius backbone_radii[] = {
    {"", "N", protor::N}, {"", "CA", protor::C4Hn}, {"", "C", protor::C3H0},
    {"", "O", protor::O1H0}, {"", "OXT", protor::O1H0},
};

// Side-chain atoms whose type differs from their element's default (sp3 carbon, carbonyl
// oxygen): sp2 and aromatic carbons, hydroxyl oxygens.
constexpr NamedAtomRadius side_chain_radii[] = {
    // Carbonyl and carboxyl carbons, and the guanidinium carbon.
    {"ASP", "CG", protor::C3H0}, {"ASN", "CG", protor::C3H0},
    {"GLU", "CD", protor::C3H0}, {"GLN", "CD", protor::C3H0},
    {"ARG", "CZ", protor::C3H0},
    // Substituted aromatic carbons.
    {"PHE", "CG", protor::C3H0}, {"TYR", "CG", protor::C3H0}, {"TYR", "CZ", protor::C3H0},
    {"TRP", "CG", protor::C3H0}, {"TRP", "CD2", protor::C3H0}, {"TRP", "CE2", protor::C3H0},
    {"HIS", "CG", protor::C3H0},
    // Aromatic carbons carrying a hydrogen.
    {"PHE", "CD1", protor::C3H1}, {"PHE", "CD2", protor::C3H1}, {"PHE", "CE1", protor::C3H1},
    {"PHE", "CE2", protor::C3H1}, {"PHE", "CZ", protor::C3H1},
    {"TYR", "CD1", protor::C3H1}, {"TYR", "CD2", protor::C3H1}, {"TYR", "CE1", protor::C3H1},
    {"TYR", "CE2", protor::C3H1},
    {"TRP", "CD1", protor::C3H1}, {"TRP", "CE3", protor::C3H1}, {"TRP", "CZ2", protor::C3H1},
    {"TRP", "CZ3", protor::C3H1}, {"TRP", "CH2", protor::C3H1},
    {"HIS", "CD2", protor::C3H1}, {"HIS", "CE1", protor::C3H1},
    // Hydroxyl oxygens.
    {"SER", "OG", protor::O2H1}, {"THR", "OG1", protor::O2H1}, {"TYR", "OH", protor::O2H1},
};

struct ElementRadius {
  std::string_view element;  // upper case, as in Atom::element
  double radius;
};

// Heavy atoms of amino acids not named in the tables above.
constexpr ElementRadius protor_element_defaults[] = {
    {"C", protor::C4Hn}, {"N", protor::N}, {"O", protor::O1H0}, {"S", protor::S}};

constexpr std::string_view standard_amino_acids[] = {
    "ALA", "ARG", "ASN", "ASP", "CYS", "GLN", "GLU", "GLY", "HIS", "ILE",
    "LEU", "LYS", "MET", "PHE", "PRO", "SER", "THR", "TRP", "TYR", "VAL"};

// Protonation-state names written by pdb2pqr, Amber and CHARMM; same heavy atoms as the parent.
struct ResidueAlias {
  std::string_view alias;
  std::string_view residue;
};
constexpr ResidueAlias amino_acid_aliases[] = {
    {"HID", "HIS"}, {"HIE", "HIS"}, {"HIP", "HIS"}, {"HSD", "HIS"}, {"HSE", "HIS"},
    {"HSP", "HIS"}, {"CYX", "CYS"}, {"CYM", "CYS"}, {"ASH", "ASP"}, {"GLH", "GLU"},
    {"LYN", "LYS"}};

// Bondi, J. Phys. Chem. 68:441 (1964). Deuterium is hydrogen.
constexpr ElementRadius bondi_radii[] = {
    {"H", 1.20},  {"D", 1.20},  {"HE", 1.40}, {"LI", 1.82}, {"C", 1.70},  {"N", 1.55},
    {"O", 1.52},  {"F", 1.47},  {"NE", 1.54}, {"NA", 2.27}, {"MG", 1.73}, {"SI", 2.10},
    {"P", 1.80},  {"S", 1.80},  {"CL", 1.75}, {"AR", 1.88}, {"K", 2.75},  {"NI", 1.63},
    {"CU", 1.40}, {"ZN", 1.39}, {"GA", 1.87}, {"AS", 1.85}, {"SE", 1.90}, {"BR", 1.85},
    {"KR", 2.02}, {"PD", 1.63}, {"AG", 1.72}, {"CD", 1.58}, {"IN", 1.93}, {"SN", 2.17},
    {"TE", 2.06}, {"I", 1.98},  {"XE", 2.16}, {"PT", 1.72}, {"AU", 1.66}, {"HG", 1.55},
    {"TL", 1.96}, {"PB", 2.02}, {"U", 1.86}};

// Mantina, Chamberlin, Valero, Cramer & Truhlar, J. Phys. Chem. A 113:5806 (2009): the
// main-group elements missing from Bondi's table.
constexpr ElementRadius mantina_radii[] = {
    {"BE", 1.53}, {"B", 1.92},  {"AL", 1.84}, {"CA", 2.31}, {"GE", 2.11}, {"RB", 3.03},
    {"SR", 2.49}, {"SB", 2.06}, {"CS", 3.43}, {"BA", 2.68}, {"BI", 2.07}, {"PO", 1.97},
    {"AT", 2.02}, {"RN", 2.20}, {"FR", 3.48}, {"RA", 2.83}};

// clang-format on

// For metals neither table covers (Fe, Mn, Co, Mo, lanthanides, ...). A van der Waals radius is
// poorly defined for a metal ion held by its ligands, and such ions sit inside the molecular
// surface, so the value matters little. 2.00 Å is a round value a little above the transition
// metals Bondi does give (Zn 1.39 Å to Ag 1.72 Å) and below calcium (2.31 Å).
constexpr double fallback_metal_radius = 2.00;

template <typename Table>
std::optional<double> element_radius_in(const Table& table, std::string_view element) {
  for (const ElementRadius& entry : table)
    if (entry.element == element) return entry.radius;
  return std::nullopt;
}

template <typename Table>
std::optional<double> named_atom_radius_in(const Table& table, std::string_view residue,
                                           std::string_view atom) {
  for (const NamedAtomRadius& entry : table)
    if ((entry.residue.empty() || entry.residue == residue) && entry.atom == atom)
      return entry.radius;
  return std::nullopt;
}

// The standard amino acid a residue name stands for, or "" for anything else.
std::string_view canonical_amino_acid(std::string_view residue) {
  for (std::string_view standard : standard_amino_acids)
    if (standard == residue) return standard;
  for (const ResidueAlias& alias : amino_acid_aliases)
    if (alias.alias == residue) return alias.residue;
  return {};
}

std::optional<double> protor_radius(const Atom& atom) {
  const std::string_view residue = canonical_amino_acid(atom.residue_name);
  if (residue.empty() || is_hydrogen(atom)) return std::nullopt;
  if (auto radius = named_atom_radius_in(backbone_radii, residue, atom.name)) return radius;
  if (auto radius = named_atom_radius_in(side_chain_radii, residue, atom.name)) return radius;
  return element_radius_in(protor_element_defaults, atom.element);
}

bool is_known_metal(const std::string& element) {
  if (element.empty() || element.size() > 2) return false;
  const gemmi::Element parsed(element);
  return parsed.elem != gemmi::El::X && parsed.is_metal();
}

std::optional<double> element_radius(const std::string& element) {
  if (auto radius = element_radius_in(bondi_radii, element)) return radius;
  if (auto radius = element_radius_in(mantina_radii, element)) return radius;
  if (is_known_metal(element)) return fallback_metal_radius;
  return std::nullopt;
}

}  // namespace

double table_radius(const Atom& atom) {
  if (auto radius = protor_radius(atom)) return *radius;
  if (auto radius = element_radius(atom.element)) return *radius;
  const std::string problem = atom.element.empty()
                                  ? "has no recognised element symbol"
                                  : "has element '" + atom.element + "', which has no known radius";
  throw InputError(describe_atom(atom) + " " + problem +
                   "; correct the element (PDB columns 77-78), or give radii explicitly in a "
                   "PQR file");
}

void assign_table_radii(Molecule& molecule) {
  for (Atom& atom : molecule.atoms) atom.radius = table_radius(atom);
  molecule.radii_source = radii_table_name();
}

const char* radii_table_name() {
  return "ProtOr (Tsai et al. 1999) for amino acids, Bondi (1964) / Mantina et al. (2009) by "
         "element";
}

}  // namespace molmesh
