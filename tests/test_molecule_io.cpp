// Reading structures: real PDB, PQR and mmCIF files with independently counted contents, the
// options (models, filters, chains), gzip and CRLF input, malformed input and the radii table.
//
// Expected atom counts, chains and coordinates below were taken from the files with grep/awk,
// not from this reader, e.g.
//   grep -c '^ATOM\|^HETATM' FILE                                  (PDB atom records)
//   awk '$1=="ATOM"||$1=="HETATM"{q+=$(NF-1)} END{print q}' FILE   (PQR net charge)

#include <gtest/gtest.h>
#include <zlib.h>

#include <cctype>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "mesher/core/error.hpp"
#include "mesher/molecule/molecule.hpp"
#include "mesher/molecule/radii.hpp"
#include "mesher/molecule/read_structure.hpp"
#include "tests/test_data.hpp"

namespace molmesh {
namespace {

using testing::apbs_example;
using testing::scratch_directory;
using testing::shared_structure;

// ---------------------------------------------------------------------------------------------
// Helpers

std::string write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  return path;
}

std::string write_gzip_file(const std::string& path, const std::string& text) {
  gzFile file = gzopen(path.c_str(), "wb");
  EXPECT_NE(file, nullptr) << path;
  if (file) {
    EXPECT_EQ(gzwrite(file, text.data(), static_cast<unsigned>(text.size())),
              static_cast<int>(text.size()));
    gzclose(file);
  }
  return path;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::string with_crlf(const std::string& text) {
  std::string result;
  for (char c : text) result += c == '\n' ? std::string("\r\n") : std::string(1, c);
  return result;
}

// The message of the InputError that `action` throws; a test failure if it throws none.
std::string error_from(const std::function<void()>& action) {
  try {
    action();
  } catch (const InputError& error) {
    return error.what();
  }
  ADD_FAILURE() << "expected an InputError";
  return {};
}

std::string error_reading(const std::string& path, const ReadOptions& options = {}) {
  return error_from([&] { read_structure(path, options); });
}

double net_charge(const Molecule& molecule) {
  double total = 0.0;
  for (const Atom& atom : molecule.atoms) total += atom.charge;
  return total;
}

std::size_t count_atoms(const Molecule& molecule, const std::function<bool(const Atom&)>& test) {
  std::size_t count = 0;
  for (const Atom& atom : molecule.atoms) count += test(atom) ? 1 : 0;
  return count;
}

// Chain ids in order of first appearance, concatenated ("AB"); "" for files without chains.
std::string chains_of(const Molecule& molecule) {
  std::string chains;
  for (const Atom& atom : molecule.atoms)
    if (chains.find(atom.chain) == std::string::npos) chains += atom.chain;
  return chains;
}

const Atom* find_atom(const Molecule& molecule, const std::string& residue, int number,
                      const std::string& name) {
  for (const Atom& atom : molecule.atoms)
    if (atom.residue_name == residue && atom.residue_number == number && atom.name == name)
      return &atom;
  return nullptr;
}

void expect_position(const Atom& atom, double x, double y, double z) {
  EXPECT_NEAR(atom.position.x(), x, 1e-9) << atom.name << " " << atom.serial;
  EXPECT_NEAR(atom.position.y(), y, 1e-9) << atom.name << " " << atom.serial;
  EXPECT_NEAR(atom.position.z(), z, 1e-9) << atom.name << " " << atom.serial;
}

void expect_same_atoms(const Molecule& expected, const Molecule& actual) {
  ASSERT_EQ(expected.atoms.size(), actual.atoms.size());
  for (std::size_t i = 0; i < expected.atoms.size(); ++i) {
    const Atom& a = expected.atoms[i];
    const Atom& b = actual.atoms[i];
    ASSERT_EQ(a.position, b.position) << "atom " << i;
    ASSERT_EQ(a.radius, b.radius) << "atom " << i;
    ASSERT_EQ(a.charge, b.charge) << "atom " << i;
    ASSERT_EQ(a.element, b.element) << "atom " << i;
    ASSERT_EQ(a.name, b.name) << "atom " << i;
    ASSERT_EQ(a.residue_name, b.residue_name) << "atom " << i;
    ASSERT_EQ(a.residue_number, b.residue_number) << "atom " << i;
    ASSERT_EQ(a.insertion_code, b.insertion_code) << "atom " << i;
    ASSERT_EQ(a.chain, b.chain) << "atom " << i;
    ASSERT_EQ(a.serial, b.serial) << "atom " << i;
    ASSERT_EQ(a.hetero, b.hetero) << "atom " << i;
  }
  EXPECT_EQ(expected.has_charges, actual.has_charges);
  EXPECT_EQ(expected.radii_source, actual.radii_source);
}

struct PdbAtom {
  int serial = 1;
  std::string name = "CA";
  char altloc = ' ';
  std::string residue = "ALA";
  char chain = 'A';
  int residue_number = 1;
  double x = 0.0, y = 0.0, z = 0.0;
  double occupancy = 1.0;
  std::string element = "C";
  bool hetero = false;
};

// A fixed-column PDB ATOM/HETATM record, 80 characters wide. Atom names shorter than four
// characters start in column 14, as the PDB writes them.
std::string pdb_line(const PdbAtom& a) {
  const std::string name = a.name.size() < 4 ? " " + a.name : a.name;
  char line[96];
  std::snprintf(line, sizeof line,
                "%-6s%5d %-4s%c%3s %c%4d    %8.3f%8.3f%8.3f%6.2f%6.2f          %2s  \n",
                a.hetero ? "HETATM" : "ATOM", a.serial, name.c_str(), a.altloc, a.residue.c_str(),
                a.chain, a.residue_number, a.x, a.y, a.z, a.occupancy, 20.0, a.element.c_str());
  return line;
}

// APBS-style PQR record: no chain id.
std::string pqr_line(int serial, const std::string& name, const std::string& residue,
                     const std::string& number, const std::string& xyz, double charge,
                     double radius) {
  std::ostringstream line;
  line << "ATOM  " << serial << "  " << name << " " << residue << " " << number << "  " << xyz
       << " " << charge << " " << radius << "\n";
  return line.str();
}

// ---------------------------------------------------------------------------------------------
// Every shared structure: atom count, chains, first and last atom

struct StructureFacts {
  const char* file;
  std::size_t atoms;
  const char* chains;  // in order of first appearance
  double first[3];
  double last[3];
};

// Counts are `grep -c '^ATOM\|^HETATM'` (PDB) or the ATOM lines (PQR), except where noted.
const StructureFacts shared_structures[] = {
    {"1cid.pdb", 1396, "A", {-17.108, 25.866, 23.850}, {-23.299, 40.313, 55.236}},
    {"1crn.pdb", 327, "A", {17.047, 14.099, 3.625}, {12.703, 4.973, 10.746}},
    // 575 atom_site rows; THR 1 OG1 and SER 5 OG have altlocs A and B (occupancy 0.50 each),
    // so one of each pair goes: 575 - 2.
    {"1fas.cif", 573, "A", {46.148, 16.581, 2.104}, {29.627, 27.168, 24.722}},
    {"1fsc_bm5_unbound_fas2.pdb", 464, "B", {-5.269, 20.801, 173.742}, {8.695, 19.558, 165.830}},
    {"1hel.pdb", 1001, "A", {3.294, 10.164, 10.266}, {-17.769, 19.416, 8.251}},
    {"1i9b_achbp_apbs.pqr", 16090, "", {67.253, 25.892, -0.145}, {68.928, 53.222, 56.718}},
    {"1j06_b_bm5_unbound_ache.pdb", 4159, "A", {34.285, 5.945, 205.958}, {38.790, 35.132, 138.613}},
    {"1mah_ache_apbs.pqr", 8279, "", {-36.576, -12.088, -13.641}, {34.029, -10.528, -4.979}},
    {"1mah_bm5_complex.pdb", 4576, "AB", {31.787, 8.114, 206.704}, {6.893, 20.157, 165.021}},
    {"1mah_fas2_apbs.pqr", 906, "", {-13.336, 3.045, 35.885}, {-2.616, 6.176, 22.613}},
    {"1ubq.pdb", 660, "A", {27.340, 24.430, 2.614}, {37.667, 43.421, 17.000}},
    {"2lzt_apbs.pqr", 1960, "", {2.967, 4.770, 13.995}, {-6.038, 20.556, 10.195}},
    // 1182 records, 48 of them in 24 A/B altloc pairs (all in residues of chains B and D).
    // Counted with an awk script applying the same rule as the reader: per residue, the atoms
    // without altloc plus the altloc of highest summed occupancy: 1182 - 24.
    {"4ins.pdb", 1158, "ABCD", {-8.863, 16.944, 14.289}, {3.296, 3.651, 33.200}},
    {"4jsv.pdb", 22194, "BDAC", {-20.014, -20.694, -17.415}, {55.165, -5.263, -39.519}},
    {"barnase_apbs.pqr", 1730, "BA", {0.439, 8.268, 18.275}, {-12.759, -2.523, -2.521}},
    {"barstar_apbs.pqr", 1403, "D", {40.847, -9.001, -5.170}, {41.885, -15.152, -20.707}},
};

class SharedStructure : public ::testing::TestWithParam<StructureFacts> {};

TEST_P(SharedStructure, HasTheCountedAtomsChainsAndEndpoints) {
  const StructureFacts& facts = GetParam();
  const std::string path = shared_structure(facts.file);
  MOLMESH_REQUIRE_FILE(path, facts.file);
  const Molecule molecule = read_structure(path);
  ASSERT_EQ(molecule.atoms.size(), facts.atoms);
  EXPECT_EQ(chains_of(molecule), facts.chains);
  expect_position(molecule.atoms.front(), facts.first[0], facts.first[1], facts.first[2]);
  expect_position(molecule.atoms.back(), facts.last[0], facts.last[1], facts.last[2]);
  EXPECT_EQ(molecule.source, path);
  for (const Atom& atom : molecule.atoms) {
    ASSERT_TRUE(atom.position.allFinite());
    ASSERT_GE(atom.radius, 0.0);
  }
}

// A file name as a test name: GoogleTest allows only letters, digits and underscores.
std::string identifier(std::string name) {
  for (char& c : name)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return name;
}

INSTANTIATE_TEST_SUITE_P(AllFiles, SharedStructure, ::testing::ValuesIn(shared_structures),
                         [](const ::testing::TestParamInfo<StructureFacts>& test) {
                           return identifier(test.param.file);
                         });

// ---------------------------------------------------------------------------------------------
// PQR contents

TEST(PqrFile, NetChargesMatchTheSources) {
  struct Expected {
    const char* file;
    double charge;
  };
  // mache sums to -10.004 and fas2 to +4.053 (rounded per-atom charges in the files).
  for (const Expected& expected :
       {Expected{"1mah_ache_apbs.pqr", -10.0}, Expected{"1mah_fas2_apbs.pqr", 4.05},
        Expected{"2lzt_apbs.pqr", 8.0}, Expected{"barnase_apbs.pqr", 2.0},
        Expected{"barstar_apbs.pqr", -5.0}}) {
    const std::string path = shared_structure(expected.file);
    MOLMESH_REQUIRE_FILE(path, expected.file);
    EXPECT_NEAR(net_charge(read_structure(path)), expected.charge, 0.01) << expected.file;
  }
}

TEST(PqrFile, KeepsRadiusZeroHydrogens) {
  struct Expected {
    const char* file;
    std::size_t zero_radius;  // awk '$NF==0'
  };
  for (const Expected& expected :
       {Expected{"2lzt_apbs.pqr", 658}, Expected{"barnase_apbs.pqr", 25},
        Expected{"barstar_apbs.pqr", 12}, Expected{"1mah_ache_apbs.pqr", 0}}) {
    const std::string path = shared_structure(expected.file);
    MOLMESH_REQUIRE_FILE(path, expected.file);
    const Molecule molecule = read_structure(path);
    EXPECT_EQ(count_atoms(molecule, [](const Atom& a) { return a.radius == 0.0; }),
              expected.zero_radius)
        << expected.file;
  }
}

TEST(PqrFile, CarriesItsOwnRadiiAndCharges) {
  const std::string path = shared_structure("2lzt_apbs.pqr");
  MOLMESH_REQUIRE_FILE(path, "2lzt_apbs.pqr");
  const Molecule molecule = read_structure(path);
  EXPECT_TRUE(molecule.has_charges);
  EXPECT_EQ(molecule.radii_source, "file");
  // First line: ATOM 1 N LYS 1 2.967 4.770 13.995 -0.3200 2.0000
  const Atom& first = molecule.atoms.front();
  EXPECT_EQ(first.serial, 1);
  EXPECT_EQ(first.name, "N");
  EXPECT_EQ(first.element, "N");
  EXPECT_EQ(first.residue_name, "LYS");
  EXPECT_EQ(first.residue_number, 1);
  EXPECT_EQ(first.chain, "");
  EXPECT_DOUBLE_EQ(first.charge, -0.32);
  EXPECT_DOUBLE_EQ(first.radius, 2.0);
  // Last line: ATOM 1960 HD23 LEU 129 ... 0.0000 0.0000
  EXPECT_EQ(molecule.atoms.back().element, "H");
}

TEST(PqrFile, ApbsMacheExample) {
  const std::string path = apbs_example("misc/mache.pqr");
  MOLMESH_REQUIRE_FILE(path, "misc/mache.pqr");
  const Molecule molecule = read_structure(path);
  EXPECT_EQ(molecule.atoms.size(), 8279u);
  EXPECT_NEAR(net_charge(molecule), -10.0, 0.01);
  EXPECT_EQ(chains_of(molecule), "");
}

TEST(PqrFile, DropsHydrogensByAtomName) {
  const std::string path = shared_structure("1mah_ache_apbs.pqr");
  MOLMESH_REQUIRE_FILE(path, "1mah_ache_apbs.pqr");
  ReadOptions options;
  options.drop_hydrogens = true;
  const Molecule molecule = read_structure(path, options);
  // 4085 atom names start with H (awk: name without leading digits ~ /^H/): 8279 - 4085.
  EXPECT_EQ(molecule.atoms.size(), 4194u);
  EXPECT_EQ(count_atoms(molecule, [](const Atom& a) { return is_hydrogen(a); }), 0u);
}

// ---------------------------------------------------------------------------------------------
// PDB and mmCIF contents

TEST(PdbFile, GetsTableRadiiAndNoCharges) {
  const std::string path = shared_structure("1crn.pdb");
  MOLMESH_REQUIRE_FILE(path, "1crn.pdb");
  const Molecule molecule = read_structure(path);
  EXPECT_FALSE(molecule.has_charges);
  EXPECT_EQ(molecule.radii_source, radii_table_name());
  EXPECT_EQ(net_charge(molecule), 0.0);
  // ATOM 56 CA ALA A 9 and ATOM 39 OG SER A 6.
  const Atom* alanine_ca = find_atom(molecule, "ALA", 9, "CA");
  ASSERT_NE(alanine_ca, nullptr);
  EXPECT_EQ(alanine_ca->serial, 56);
  EXPECT_EQ(alanine_ca->element, "C");
  EXPECT_DOUBLE_EQ(alanine_ca->radius, 1.88);
  const Atom* serine_og = find_atom(molecule, "SER", 6, "OG");
  ASSERT_NE(serine_og, nullptr);
  EXPECT_DOUBLE_EQ(serine_og->radius, 1.46);
}

TEST(PdbFile, DropsThe58WatersOfUbiquitin) {
  const std::string path = shared_structure("1ubq.pdb");
  MOLMESH_REQUIRE_FILE(path, "1ubq.pdb");
  ReadOptions options;
  options.drop_water = true;
  const Molecule molecule = read_structure(path, options);
  EXPECT_EQ(molecule.atoms.size(), 660u - 58u);
  EXPECT_EQ(count_atoms(molecule, [](const Atom& a) { return is_water_residue(a.residue_name); }),
            0u);
}

TEST(PdbFile, InsulinZincIonsAndHetatmFilter) {
  const std::string path = shared_structure("4ins.pdb");
  MOLMESH_REQUIRE_FILE(path, "4ins.pdb");
  const Molecule molecule = read_structure(path);
  // HETATM 835 ZN ZN B 101 and HETATM 836 ZN ZN D 101.
  const std::size_t zinc = count_atoms(
      molecule, [](const Atom& a) { return a.element == "ZN" && a.hetero && a.radius == 1.39; });
  EXPECT_EQ(zinc, 2u);

  ReadOptions options;
  options.drop_hetatm = true;
  // 1182 - 352 HETATM = 830 ATOM records, less the 24 dropped altloc partners.
  EXPECT_EQ(read_structure(path, options).atoms.size(), 830u - 24u);
}

TEST(PdbFile, ChainSelectionOnTheMahComplex) {
  const std::string path = shared_structure("1mah_bm5_complex.pdb");
  MOLMESH_REQUIRE_FILE(path, "1mah_bm5_complex.pdb");
  ReadOptions options;
  options.chains = {"A"};
  EXPECT_EQ(read_structure(path, options).atoms.size(), 4116u);  // awk substr($0,22,1)=="A"
  options.chains = {"B"};
  const Molecule toxin = read_structure(path, options);
  EXPECT_EQ(toxin.atoms.size(), 460u);
  EXPECT_EQ(chains_of(toxin), "B");
  options.chains = {"A", "B"};
  EXPECT_EQ(read_structure(path, options).atoms.size(), 4576u);
}

// Tables molmesh does not use are not read, whatever their numbers; numbers in _atom_site that
// gemmi would overflow on get an error naming the column.
TEST(MmcifFile, OnlyTheAtomSiteTableIsReadAndItsIntegersAreChecked) {
  const std::string atoms =
      "data_x\nloop_\n_atom_site.group_PDB\n_atom_site.id\n_atom_site.type_symbol\n_atom_site.label_atom_id\n"
      "_atom_site.label_alt_id\n_atom_site.label_comp_id\n_atom_site.label_asym_id\n_atom_site.label_seq_id\n"
      "_atom_site.Cartn_x\n_atom_site.Cartn_y\n_atom_site.Cartn_z\n_atom_site.occupancy\n"
      "_atom_site.B_iso_or_equiv\n_atom_site.auth_seq_id\n";
  const std::string connections =
      "loop_\n_struct_conn.id\n_struct_conn.ptnr1_label_seq_id\n_struct_conn.ptnr1_auth_seq_id\n"
      "covale1 -2222222222222 99999999999999\n";
  const Molecule molecule = read_structure_from_text(
      atoms + "ATOM 1 C CA . ALA A 1 1.0 2.0 3.0 1.0 0.0 5\n" + connections, "small.cif", StructureFormat::mmcif);
  ASSERT_EQ(molecule.atoms.size(), 1u);
  EXPECT_EQ(molecule.atoms[0].residue_number, 5);
  try {
    (void)read_structure_from_text(atoms + "ATOM 1 C CA . ALA A 1 1.0 2.0 3.0 1.0 0.0 -22222222222\n", "huge.cif",
                                   StructureFormat::mmcif);
    FAIL() << "a twelve-digit residue number was accepted";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("_atom_site.auth_seq_id"), std::string::npos) << error.what();
  }
}

TEST(MmcifFile, FasciculinWithWaters) {
  const std::string path = shared_structure("1fas.cif");
  MOLMESH_REQUIRE_FILE(path, "1fas.cif");
  const Molecule molecule = read_structure(path);
  // 105 HETATM rows, all HOH; chain from auth_asym_id (label_asym_id B is the waters' entity).
  EXPECT_EQ(count_atoms(molecule, [](const Atom& a) { return a.hetero; }), 105u);
  EXPECT_EQ(chains_of(molecule), "A");
  EXPECT_EQ(
      count_atoms(molecule, [](const Atom& a) { return a.name == "OG1" && a.residue_number == 1; }),
      1u);
  const Atom& first = molecule.atoms.front();  // ATOM 1 N N . THR A 1 1 ? 46.148 ...
  EXPECT_EQ(first.serial, 1);
  EXPECT_EQ(first.residue_name, "THR");
  EXPECT_EQ(first.element, "N");
  EXPECT_DOUBLE_EQ(first.radius, 1.64);

  ReadOptions options;
  options.drop_water = true;
  EXPECT_EQ(read_structure(path, options).atoms.size(), 573u - 105u);
}

// ---------------------------------------------------------------------------------------------
// Compressed and CRLF copies

class CopiedInput : public ::testing::TestWithParam<const char*> {};

TEST_P(CopiedInput, GzipAndCrlfCopiesReadTheSame) {
  const std::string original = shared_structure(GetParam());
  MOLMESH_REQUIRE_FILE(original, GetParam());
  const std::string text = read_text(original);
  const std::string name = GetParam();
  const std::string dir = scratch_directory("copies-" + identifier(name));
  const Molecule expected = read_structure(original);

  const std::string gzipped = write_gzip_file(dir + "/" + name + ".gz", text);
  const std::string crlf = write_file(dir + "/crlf-" + name, with_crlf(text));
  const std::string both = write_gzip_file(dir + "/crlf-" + name + ".GZ", with_crlf(text));
  for (const std::string& copy : {gzipped, crlf, both}) {
    SCOPED_TRACE(copy);
    expect_same_atoms(expected, read_structure(copy));
  }
}

INSTANTIATE_TEST_SUITE_P(EachFormat, CopiedInput,
                         ::testing::Values("1crn.pdb", "2lzt_apbs.pqr", "1fas.cif"),
                         [](const ::testing::TestParamInfo<const char*>& test) {
                           return identifier(test.param);
                         });

// ---------------------------------------------------------------------------------------------
// Models and alternate locations, on files the tests write

std::string two_model_pdb() {
  PdbAtom n{1, "N"};
  n.element = "N";
  PdbAtom ca{2, "CA"};
  std::string text = "MODEL        1\n";
  n.x = 1.0;
  ca.x = 2.0;
  text += pdb_line(n) + pdb_line(ca) + "ENDMDL\nMODEL        2\n";
  n.x = 11.0;
  ca.x = 12.0;
  text += pdb_line(n) + pdb_line(ca) + "ENDMDL\nEND\n";
  return text;
}

TEST(Models, PdbTakesTheRequestedModel) {
  const std::string path =
      write_file(scratch_directory("pdb-models") + "/two.pdb", two_model_pdb());
  const Molecule first = read_structure(path);
  ASSERT_EQ(first.atoms.size(), 2u);
  EXPECT_DOUBLE_EQ(first.atoms[0].position.x(), 1.0);

  ReadOptions options;
  options.model = 2;
  const Molecule second = read_structure(path, options);
  ASSERT_EQ(second.atoms.size(), 2u);
  EXPECT_DOUBLE_EQ(second.atoms[0].position.x(), 11.0);
  EXPECT_DOUBLE_EQ(second.atoms[1].position.x(), 12.0);

  options.model = 3;
  const std::string message = error_reading(path, options);
  EXPECT_NE(message.find(path), std::string::npos) << message;
  EXPECT_NE(message.find("model 3"), std::string::npos) << message;
  EXPECT_NE(message.find("2 models"), std::string::npos) << message;
}

TEST(Models, PqrTakesTheRequestedModel) {
  const std::string text = "REMARK two frames\nMODEL 1\n" +
                           pqr_line(1, "N", "ALA", "1", "1.0 0.0 0.0", -0.3, 1.8) +
                           "ENDMDL\nMODEL 2\n" +
                           pqr_line(1, "N", "ALA", "1", "5.0 0.0 0.0", -0.3, 1.8) + "ENDMDL\nEND\n";
  const std::string path = write_file(scratch_directory("pqr-models") + "/two.pqr", text);
  EXPECT_DOUBLE_EQ(read_structure(path).atoms.at(0).position.x(), 1.0);
  ReadOptions options;
  options.model = 2;
  EXPECT_DOUBLE_EQ(read_structure(path, options).atoms.at(0).position.x(), 5.0);
  options.model = 3;
  EXPECT_NE(error_reading(path, options).find("2 models"), std::string::npos);
}

TEST(AlternateLocations, KeepTheMoreOccupiedConformer) {
  PdbAtom n{1, "N"};
  n.residue = "SER";
  n.element = "N";
  PdbAtom ca{2, "CA"};
  ca.residue = "SER";
  PdbAtom og_a{3, "OG", 'A'};
  og_a.residue = "SER";
  og_a.element = "O";
  og_a.occupancy = 0.3;
  og_a.x = 5.0;
  PdbAtom og_b = og_a;
  og_b.serial = 4;
  og_b.altloc = 'B';
  og_b.occupancy = 0.7;
  og_b.x = 7.0;
  const std::string path = write_file(scratch_directory("altloc") + "/altloc.pdb",
                                      pdb_line(n) + pdb_line(ca) + pdb_line(og_a) + pdb_line(og_b));
  const Molecule molecule = read_structure(path);
  ASSERT_EQ(molecule.atoms.size(), 3u);
  EXPECT_EQ(molecule.atoms[2].name, "OG");
  EXPECT_EQ(molecule.atoms[2].serial, 4);
  EXPECT_DOUBLE_EQ(molecule.atoms[2].position.x(), 7.0);
}

TEST(Labels, InsertionCodesAndPqrElements) {
  const std::string text =
      "ATOM  1 N GLY 52A 0 0 0 -0.3 1.8\n"
      "ATOM  2 1HB ALA 53 1 0 0 0.1 0.0\n"
      "ATOM  3 CA ALA 53 2 0 0 0.1 1.9\n"
      "HETATM 4 CL CL 60 3 0 0 -1 1.75\n"
      "ATOM  5 CA CA 61 4 0 0 2 2.0\n"
      "ATOM 6 O HOH X 70 5 0 0 -0.8 1.5\n";
  const Molecule molecule = read_structure_from_text(text, "labels.pqr", StructureFormat::pqr);
  ASSERT_EQ(molecule.atoms.size(), 6u);
  EXPECT_EQ(molecule.atoms[0].residue_number, 52);
  EXPECT_EQ(molecule.atoms[0].insertion_code, 'A');
  EXPECT_EQ(molecule.atoms[1].element, "H");
  EXPECT_EQ(molecule.atoms[1].insertion_code, ' ');
  EXPECT_EQ(molecule.atoms[2].element, "C");   // alpha carbon, not calcium
  EXPECT_EQ(molecule.atoms[3].element, "CL");  // HETATM ion
  EXPECT_TRUE(molecule.atoms[3].hetero);
  EXPECT_EQ(molecule.atoms[4].element, "CA");  // residue named after the atom: calcium
  EXPECT_EQ(molecule.atoms[5].chain, "X");

  PdbAtom inserted{7, "CA"};
  inserted.residue_number = 27;
  std::string line = pdb_line(inserted);
  line[26] = 'B';
  const Molecule pdb = read_structure_from_text(line, "inserted.pdb", StructureFormat::pdb);
  EXPECT_EQ(pdb.atoms.at(0).residue_number, 27);
  EXPECT_EQ(pdb.atoms.at(0).insertion_code, 'B');
}

TEST(Labels, PqrFieldsGluedInPdbColumns) {
  // pdb2pqr writes PDB's columns: a chain id runs into a four-digit residue number, and a
  // coordinate of -100 Å or less into the one before it.
  const std::string text =
      "ATOM   7001  CA  ALA A1000    -12.345-100.123  42.000  0.1000 1.9000\n"
      "ATOM   7002  CB  ALA AB1001C  -101.500-102.250-103.125 -0.1800 1.9000\n"
      "ATOM   7003  N   GLY B  12      1.000   2.000   3.000 -0.4000 1.8500\n";
  const Molecule molecule = read_structure_from_text(text, "glued.pqr", StructureFormat::pqr);
  ASSERT_EQ(molecule.atoms.size(), 3u);
  EXPECT_EQ(molecule.atoms[0].chain, "A");
  EXPECT_EQ(molecule.atoms[0].residue_number, 1000);
  EXPECT_DOUBLE_EQ(molecule.atoms[0].position.x(), -12.345);
  EXPECT_DOUBLE_EQ(molecule.atoms[0].position.y(), -100.123);
  EXPECT_DOUBLE_EQ(molecule.atoms[0].position.z(), 42.0);
  EXPECT_DOUBLE_EQ(molecule.atoms[0].charge, 0.1);
  EXPECT_EQ(molecule.atoms[1].chain, "AB");
  EXPECT_EQ(molecule.atoms[1].residue_number, 1001);
  EXPECT_EQ(molecule.atoms[1].insertion_code, 'C');
  EXPECT_DOUBLE_EQ(molecule.atoms[1].position.x(), -101.5);
  EXPECT_DOUBLE_EQ(molecule.atoms[1].position.y(), -102.25);
  EXPECT_DOUBLE_EQ(molecule.atoms[1].position.z(), -103.125);
  EXPECT_DOUBLE_EQ(molecule.atoms[1].charge, -0.18);
  EXPECT_DOUBLE_EQ(molecule.atoms[1].radius, 1.9);
  EXPECT_EQ(molecule.atoms[2].chain, "B");
  EXPECT_EQ(molecule.atoms[2].residue_number, 12);
}

TEST(PqrFile, ApbsPbsamChainGluedToResidueNumber) {
  // APBS's PB-SAM example writes chain and residue number as one field, "A0".
  const std::string path = apbs_example("pbsam-gly/gly_cg.pqr");
  MOLMESH_REQUIRE_FILE(path, "pbsam-gly/gly_cg.pqr");
  const Molecule molecule = read_structure(path);
  // The file's own count and charges, read here by splitting each line on whitespace.
  std::istringstream lines(read_text(path));
  std::size_t records = 0;
  double charge = 0.0;
  for (std::string line; std::getline(lines, line);) {
    std::istringstream fields(line);
    std::vector<std::string> words{std::istream_iterator<std::string>(fields), std::istream_iterator<std::string>()};
    if (words.empty() || words[0] != "ATOM") continue;
    ++records;
    charge += std::stod(words[words.size() - 2]);
  }
  ASSERT_EQ(molecule.atoms.size(), records);
  EXPECT_NEAR(net_charge(molecule), charge, 1e-9);
  for (const Atom& atom : molecule.atoms) {
    EXPECT_EQ(atom.chain, "A");
    EXPECT_EQ(atom.residue_number, 0);
  }
}

// ---------------------------------------------------------------------------------------------
// Formats and file names

TEST(Formats, FromNamesAndFileNames) {
  EXPECT_EQ(parse_structure_format("PDB"), StructureFormat::pdb);
  EXPECT_EQ(parse_structure_format("pqr"), StructureFormat::pqr);
  EXPECT_EQ(parse_structure_format("cif"), StructureFormat::mmcif);
  EXPECT_EQ(parse_structure_format("mmcif"), StructureFormat::mmcif);
  EXPECT_EQ(parse_structure_format("auto"), StructureFormat::automatic);
  EXPECT_NE(error_from([] { parse_structure_format("xyz"); }).find("'xyz'"), std::string::npos);

  EXPECT_EQ(format_from_file_name("a/b/1ABC.PDB.GZ"), StructureFormat::pdb);
  EXPECT_EQ(format_from_file_name("pdb1abc.ent"), StructureFormat::pdb);
  EXPECT_EQ(format_from_file_name("x.pqr"), StructureFormat::pqr);
  EXPECT_EQ(format_from_file_name("x.mmCIF.gz"), StructureFormat::mmcif);
  EXPECT_EQ(format_from_file_name("x.cif"), StructureFormat::mmcif);
}

TEST(Formats, ExplicitFormatOverridesTheFileName) {
  const std::string path = write_file(scratch_directory("explicit-format") + "/atoms.txt",
                                      pqr_line(1, "N", "ALA", "1", "1 2 3", 0.5, 1.5));
  ReadOptions options;
  options.format = StructureFormat::pqr;
  EXPECT_EQ(read_structure(path, options).atoms.size(), 1u);
}

TEST(Formats, TextInMemoryNeedsAnExplicitFormat) {
  const std::string message =
      error_from([] { read_structure_from_text("", "memory", StructureFormat::automatic); });
  EXPECT_NE(message.find("memory"), std::string::npos) << message;
}

// ---------------------------------------------------------------------------------------------
// Malformed input: every message names the file, and the line where one is at fault

class MalformedInput : public ::testing::Test {
 protected:
  std::string write(const std::string& name, const std::string& text) {
    return write_file(dir_ + "/" + name, text);
  }
  // The error for `text` stored as `name`, checked to name the file (and the line, if given).
  std::string error_for(const std::string& name, const std::string& text, long line = 0,
                        const ReadOptions& options = {}) {
    const std::string path = write(name, text);
    const std::string message = error_reading(path, options);
    EXPECT_NE(message.find(path), std::string::npos) << message;
    if (line > 0) {
      EXPECT_NE(message.find(":" + std::to_string(line) + ":"), std::string::npos) << message;
    }
    return message;
  }
  static bool contains(const std::string& text, const std::string& part) {
    return text.find(part) != std::string::npos;
  }
  // One directory per test, so that tests run as parallel processes do not share one.
  std::string dir_ = scratch_directory(
      std::string("malformed-") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
};

TEST_F(MalformedInput, EmptyFiles) {
  for (const char* name : {"empty.pdb", "empty.pqr", "empty.cif"})
    EXPECT_TRUE(contains(error_for(name, ""), "no atoms")) << name;
}

TEST_F(MalformedInput, OnlyRemarks) {
  const std::string remarks = "REMARK   1 nothing here\nREMARK   2 still nothing\nEND\n";
  EXPECT_TRUE(contains(error_for("remarks.pdb", remarks), "no atoms"));
  EXPECT_TRUE(contains(error_for("remarks.pqr", remarks), "no atoms"));
}

TEST_F(MalformedInput, NonNumericPdbCoordinate) {
  std::string bad = pdb_line(PdbAtom{2, "CB"});
  bad.replace(30, 8, "     abc");
  const std::string message =
      error_for("letters.pdb", "REMARK   1 x\n" + pdb_line(PdbAtom{}) + bad, 3);
  EXPECT_TRUE(contains(message, "x coordinate 'abc' (columns 31-38) is not a number")) << message;
}

TEST_F(MalformedInput, WhitespaceSeparatedPdbPointsToPqr) {
  // Fields a space apart, as some tools write them, put the coordinates off their columns.
  const std::string line = "ATOM      1  ION   ION     1      -3.000   0.000   0.000  1.00 2.00\n";
  const std::string message = error_for("spaced.pdb", line, 1);
  EXPECT_TRUE(contains(message, "y coordinate")) << message;
  EXPECT_TRUE(contains(message, "--format pqr")) << message;
}

TEST_F(MalformedInput, InfinitePdbCoordinateAndOccupancy) {
  std::string infinite = pdb_line(PdbAtom{});
  infinite.replace(46, 8, "     inf");
  EXPECT_TRUE(contains(error_for("infinite.pdb", infinite, 1), "z coordinate 'inf' is not finite"));
  std::string occupancy = pdb_line(PdbAtom{});
  occupancy.replace(54, 6, "  one ");
  EXPECT_TRUE(contains(error_for("occupancy.pdb", occupancy, 1), "occupancy 'one'"));
}

TEST_F(MalformedInput, ShortPdbAtomRecord) {
  const std::string message =
      error_for("short.pdb", pdb_line(PdbAtom{}) + "ATOM      2  CB  ALA A   1      1.0\n", 2);
  EXPECT_TRUE(contains(message, "too short")) << message;
}

TEST_F(MalformedInput, NanPqrCoordinate) {
  const std::string text = pqr_line(1, "N", "ALA", "1", "1.0 nan 3.0", 0.1, 1.5);
  EXPECT_TRUE(contains(error_for("nan.pqr", text, 1), "y coordinate 'nan' is not finite"));
}

TEST_F(MalformedInput, InfinitePqrCoordinate) {
  const std::string text = "REMARK\n" + pqr_line(1, "N", "ALA", "1", "-inf 2.0 3.0", 0.1, 1.5);
  EXPECT_TRUE(contains(error_for("inf.pqr", text, 2), "x coordinate '-inf' is not finite"));
}

TEST_F(MalformedInput, NegativePqrRadius) {
  const std::string text = pqr_line(1, "N", "ALA", "1", "1 2 3", 0.1, -1.5);
  EXPECT_TRUE(contains(error_for("negative.pqr", text, 1), "radius '-1.5' is negative"));
}

TEST_F(MalformedInput, NonNumericPqrCharge) {
  const std::string text = "ATOM 1 N ALA 1 1 2 3 minus 1.5\n";
  EXPECT_TRUE(contains(error_for("charge.pqr", text, 1), "charge 'minus' is not a number"));
}

TEST_F(MalformedInput, WrongPqrFieldCount) {
  const std::string text =
      pqr_line(1, "N", "ALA", "1", "1 2 3", 0.1, 1.5) + "ATOM 2 CA ALA 1 1 2 3 0.1\n";
  const std::string message = error_for("fields.pqr", text, 2);
  EXPECT_TRUE(contains(message, "9 fields")) << message;
}

TEST_F(MalformedInput, PqrFieldGluedToLetters) {
  // Only decimal numbers glued by their minus signs come apart; anything else stays one field.
  const std::string message = error_for("letters.pqr", "ATOM 1 N ALA 1 1.0-2.0x 3.0 0.1 1.5\n", 1);
  EXPECT_TRUE(contains(message, "9 fields")) << message;
}

TEST_F(MalformedInput, BrokenMmcif) {
  const std::string message =
      error_for("broken.cif", "data_x\nloop_\n_atom_site.id\n_atom_site.Cartn_x\n'1 2\n");
  EXPECT_TRUE(contains(message, "mmCIF")) << message;
}

// A minimal mmCIF atom_site table; `rows` are its data lines.
std::string mmcif_with_atoms(const std::string& rows) {
  std::string text = "data_test\nloop_\n";
  for (const char* column :
       {"group_PDB", "id", "type_symbol", "label_atom_id", "label_alt_id", "label_comp_id",
        "label_asym_id", "label_seq_id", "Cartn_x", "Cartn_y", "Cartn_z", "occupancy",
        "B_iso_or_equiv", "auth_seq_id", "auth_asym_id", "pdbx_PDB_model_num"})
    text += std::string("_atom_site.") + column + "\n";
  return text + rows;
}

TEST_F(MalformedInput, UnknownMmcifCoordinate) {
  const std::string rows =
      "ATOM 1 N N . ALA A 1 1.0 2.0 3.0 1.0 20.0 1 A 1\n"
      "ATOM 2 C CA . ALA A 1 ? 2.0 3.0 1.0 20.0 1 A 1\n";
  const std::string message = error_for("unknown.cif", mmcif_with_atoms(rows));
  EXPECT_TRUE(contains(message, "atom 2 'CA'")) << message;
  EXPECT_TRUE(contains(message, "finite")) << message;
}

TEST_F(MalformedInput, TruncatedGzip) {
  const std::string text = pqr_line(1, "N", "ALA", "1", "1 2 3", 0.1, 1.5);
  std::string whole;
  for (int i = 0; i < 2000; ++i) whole += text;
  const std::string gzipped = read_text(write_gzip_file(dir_ + "/whole.pqr.gz", whole));
  const std::string path = write("cut.pqr.gz", gzipped.substr(0, gzipped.size() / 2));
  const std::string message = error_reading(path);
  EXPECT_TRUE(contains(message, path)) << message;
  EXPECT_TRUE(contains(message, "ends early")) << message;
}

TEST_F(MalformedInput, UnknownExtension) {
  const std::string message = error_for("atoms.xyz", pdb_line(PdbAtom{}));
  EXPECT_TRUE(contains(message, ".pdb")) << message;
  EXPECT_TRUE(contains(message, ".pqr")) << message;
  EXPECT_TRUE(contains(message, ".cif")) << message;
  EXPECT_TRUE(contains(message, "--format")) << message;
}

TEST_F(MalformedInput, MissingFile) {
  const std::string path = dir_ + "/does-not-exist.pdb";
  const std::string message = error_reading(path);
  EXPECT_TRUE(contains(message, path)) << message;
}

TEST_F(MalformedInput, RequestedChainAbsent) {
  PdbAtom b{2, "CA"};
  b.chain = 'B';
  ReadOptions options;
  options.chains = {"C"};
  const std::string message =
      error_for("chains.pdb", pdb_line(PdbAtom{}) + pdb_line(b), 0, options);
  EXPECT_TRUE(contains(message, "'C'")) << message;
  EXPECT_TRUE(contains(message, "A, B")) << message;
}

TEST_F(MalformedInput, FiltersLeaveNothing) {
  PdbAtom water{1, "O"};
  water.residue = "HOH";
  water.element = "O";
  water.hetero = true;
  ReadOptions options;
  options.drop_water = true;
  const std::string message = error_for("water.pdb", pdb_line(water), 0, options);
  EXPECT_TRUE(contains(message, "no atoms")) << message;
  EXPECT_TRUE(contains(message, "water")) << message;
}

TEST_F(MalformedInput, UnknownElementNamesTheAtom) {
  PdbAtom odd{17, "QX1"};
  odd.residue = "LIG";
  odd.element = "QX";
  odd.hetero = true;
  const std::string message = error_for("element.pdb", pdb_line(odd));
  EXPECT_TRUE(contains(message, "17")) << message;
  EXPECT_TRUE(contains(message, "LIG")) << message;
  EXPECT_TRUE(contains(message, "PQR")) << message;
}

// ---------------------------------------------------------------------------------------------
// Radii table

Atom atom_named(const std::string& residue, const std::string& name, const std::string& element) {
  Atom atom;
  atom.residue_name = residue;
  atom.name = name;
  atom.element = element;
  return atom;
}

TEST(Radii, ProtOrForAminoAcids) {
  EXPECT_DOUBLE_EQ(table_radius(atom_named("ALA", "CA", "C")), 1.88);
  EXPECT_DOUBLE_EQ(table_radius(atom_named("GLY", "C", "C")), 1.61);
  EXPECT_DOUBLE_EQ(table_radius(atom_named("LEU", "N", "N")), 1.64);
  EXPECT_DOUBLE_EQ(table_radius(atom_named("LEU", "O", "O")), 1.42);
  EXPECT_DOUBLE_EQ(table_radius(atom_named("LEU", "OXT", "O")), 1.42);
  EXPECT_DOUBLE_EQ(table_radius(atom_named("LEU", "CD1", "C")), 1.88);
  EXPECT_DOUBLE_EQ(table_radius(atom_named("SER", "OG", "O")), 1.46);
  EXPECT_DOUBLE_EQ(table_radius(atom_named("TYR", "OH", "O")), 1.46);
  EXPECT_DOUBLE_EQ(table_radius(atom_named("ASP", "CG", "C")), 1.61);
  EXPECT_DOUBLE_EQ(table_radius(atom_named("ASP", "OD1", "O")), 1.42);
  EXPECT_DOUBLE_EQ(table_radius(atom_named("PHE", "CZ", "C")), 1.76);
  EXPECT_DOUBLE_EQ(table_radius(atom_named("TYR", "CZ", "C")), 1.61);
  EXPECT_DOUBLE_EQ(table_radius(atom_named("TRP", "CE2", "C")), 1.61);
  EXPECT_DOUBLE_EQ(table_radius(atom_named("HIE", "CE1", "C")), 1.76);
  EXPECT_DOUBLE_EQ(table_radius(atom_named("ARG", "CZ", "C")), 1.61);
  EXPECT_DOUBLE_EQ(table_radius(atom_named("LYS", "NZ", "N")), 1.64);
  EXPECT_DOUBLE_EQ(table_radius(atom_named("MET", "SD", "S")), 1.77);
}

TEST(Radii, ElementsOutsideAminoAcids) {
  EXPECT_DOUBLE_EQ(table_radius(atom_named("ZN", "ZN", "ZN")), 1.39);   // Bondi
  EXPECT_DOUBLE_EQ(table_radius(atom_named("HOH", "O", "O")), 1.52);    // Bondi
  EXPECT_DOUBLE_EQ(table_radius(atom_named("ALA", "HA", "H")), 1.20);   // Bondi
  EXPECT_DOUBLE_EQ(table_radius(atom_named("SO4", "S", "S")), 1.80);    // Bondi
  EXPECT_DOUBLE_EQ(table_radius(atom_named("CA", "CA", "CA")), 2.31);   // Mantina
  EXPECT_DOUBLE_EQ(table_radius(atom_named("HEM", "FE", "FE")), 2.00);  // fallback for metals
}

TEST(Radii, UnknownElementIsAnError) {
  Atom odd = atom_named("LIG", "XX1", "XX");
  odd.serial = 123;
  const std::string message = error_from([&] { table_radius(odd); });
  EXPECT_NE(message.find("123"), std::string::npos) << message;
  EXPECT_NE(message.find("XX1"), std::string::npos) << message;
  EXPECT_NE(message.find("LIG"), std::string::npos) << message;
  EXPECT_NE(message.find("PQR"), std::string::npos) << message;
  EXPECT_NE(error_from([] { table_radius(atom_named("LIG", "Q", "")); }).find("element"),
            std::string::npos);
}

TEST(MoleculePredicates, WaterAndHydrogen) {
  for (const char* water : {"HOH", "WAT", "H2O", "DOD", "TIP3", "SOL"})
    EXPECT_TRUE(is_water_residue(water)) << water;
  EXPECT_FALSE(is_water_residue("HIS"));
  EXPECT_TRUE(is_hydrogen(atom_named("ALA", "H", "H")));
  EXPECT_TRUE(is_hydrogen(atom_named("ALA", "D", "D")));
  EXPECT_FALSE(is_hydrogen(atom_named("HG", "HG", "HG")));
}

}  // namespace
}  // namespace molmesh
