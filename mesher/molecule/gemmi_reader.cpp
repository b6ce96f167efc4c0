// PDB and mmCIF input through gemmi.

#include "mesher/molecule/gemmi_reader.hpp"

#include <algorithm>
#include <gemmi/cif.hpp>
#include <gemmi/mmcif.hpp>
#include <gemmi/pdb.hpp>
#include <cstdio>
#include <limits>
#include <map>

#include "mesher/core/error.hpp"
#include "mesher/molecule/text_fields.hpp"

namespace molmesh {

using namespace text;

namespace {


// gemmi recognises atom records by their first four letters, case-insensitively.
bool is_pdb_atom_record(std::string_view line) {
  const std::string record = upper_case(line.substr(0, 4));
  return record == "ATOM" || record == "HETA";
}

// gemmi reads numbers without checking them ("abc" becomes 0), so the columns it will read are
// checked here first, where the line number is still known.
void validate_pdb_atom_line(std::string_view line, const std::string& file, long number) {
  constexpr std::size_t coordinates_end = 54;
  if (line.size() < coordinates_end)
    throw line_error(file, number,
                     "ATOM/HETATM record is " + std::to_string(line.size()) +
                         " characters long, too short for the x, y, z columns 31-54");
  // A file whose fields are whitespace-separated (as some tools write "PDB" files) fails here;
  // such records read as PQR.
  constexpr struct {
    std::size_t begin;
    const char* name;
  } coordinates[3] = {{30, "x coordinate"}, {38, "y coordinate"}, {46, "z coordinate"}};
  for (const auto& coordinate : coordinates) {
    const std::string_view field = line.substr(coordinate.begin, 8);
    if (!parse_number(field))
      throw line_error(file, number,
                       std::string(coordinate.name) + " '" + std::string(trim(field)) + "' (columns " +
                           std::to_string(coordinate.begin + 1) + "-" + std::to_string(coordinate.begin + 8) +
                           ") is not a number; PDB records keep x, y and z in columns 31-54. If the file's "
                           "fields are separated by whitespace instead, read it as PQR with --format pqr");
    checked_number(field, coordinate.name, file, number);
  }
  const std::string_view occupancy = line.substr(coordinates_end, 6);
  if (!trim(occupancy).empty()) checked_number(occupancy, "occupancy", file, number);
}

// gemmi compares record and residue names by packing their bytes into an int, which is undefined
// for bytes beyond ASCII; there they only come from binary or mis-encoded files anyway.
void require_ascii(std::string_view columns, const char* what, const std::string& file, long number) {
  for (std::size_t c = 0; c < columns.size(); ++c) {
    const auto byte = static_cast<unsigned char>(columns[c]);
    if (byte < 0x80) continue;
    char hex[8];
    std::snprintf(hex, sizeof hex, "0x%02X", byte);
    throw line_error(file, number,
                     std::string(what) + " holds the byte " + hex + " at column " + std::to_string(c + 1) +
                         ", which is not ASCII; PDB files are plain text (is this a binary file, or "
                         "not PDB? give the format with --format)");
  }
}

void validate_pdb_lines(const std::string& text, const std::string& file) {
  constexpr std::size_t record_name_end = 6, residue_fields_end = 27;
  // gemmi's line reader ends a line at a NUL byte and takes what follows for the start of the
  // next record, so its idea of the lines would no longer match the checks here.
  reject_nul_bytes(text, file, "PDB");
  for_each_line(text, [&](std::string_view line, long number) {
    require_ascii(line.substr(0, record_name_end), "the record name (columns 1-6)", file, number);
    if (!is_pdb_atom_record(line)) return;
    require_ascii(line.substr(0, residue_fields_end), "the atom and residue names (columns 1-27)", file, number);
    validate_pdb_atom_line(line, file, number);
  });
}

// gemmi reports errors as plain exceptions; the user needs to know which file they are about.
template <typename Parse>
gemmi::Structure parse_with_gemmi(const std::string& source, const char* format, Parse parse) {
  try {
    return parse();
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& error) {
    throw InputError(source + ": cannot read as " + format + ": " + error.what() +
                     " (is the file complete, and is it " + format + "? If it is in another format, give that with --format)");
  }
}

// The text gemmi is given, line by line as it reads it.
// - Columns 79-80 of atom records hold the formal charge, which molmesh does not use, and which
//   some processed files fill with other numbers (Docking Benchmark files put a counter in
//   columns 77-80) that gemmi rejects: atom records end after column 78.
// - Other lines end after column 120, where gemmi stops reading a line; cut here, the rest
//   cannot be taken for a record of its own (gemmi's own skipping of it stops at the first byte
//   beyond ASCII).
// - Shorter lines are padded with blanks to the 80 columns of the format, which mean empty
//   fields: gemmi reads some fields (the distance of SSBOND and LINK records) by column without
//   looking at the line's length.
std::string text_for_gemmi(const std::string& text) {
  constexpr std::size_t formal_charge_start = 78, pdb_line_length = 80, gemmi_line_length = 120;
  std::string result;
  result.reserve(text.size() + text.size() / 4);
  for_each_line(text, [&](std::string_view line, long) {
    line = line.substr(0, is_pdb_atom_record(line) ? formal_charge_start : gemmi_line_length);
    result.append(line);
    if (line.size() < pdb_line_length) result.append(pdb_line_length - line.size(), ' ');
    result.append(1, '\n');
  });
  return result;
}

gemmi::Structure parse_pdb(const std::string& text, const std::string& source) {
  validate_pdb_lines(text, source);
  const std::string gemmi_text = text_for_gemmi(text);
  return parse_with_gemmi(source, "PDB", [&] { return gemmi::read_pdb_string(gemmi_text, source); });
}

// gemmi skips an _atom_site table that lacks any column it requires, leaving no atoms; saying
// which columns those are is more use than "no atoms".
void check_atom_site_columns(const gemmi::cif::Block& block, const gemmi::Structure& structure,
                             const std::string& source) {
  if (structure.models.empty() && block.has_tag("_atom_site.Cartn_x"))
    throw InputError(source +
                     ": the _atom_site table lacks a column needed to read it; it "
                     "must have id, type_symbol, label_alt_id, label_asym_id, auth_seq_id, "
                     "Cartn_x, Cartn_y, Cartn_z, occupancy and B_iso_or_equiv");
}

// Only the _atom_site table is read: gemmi would also parse connectivity, secondary structure
// and sequence tables, which molmesh does not use, and whose integer fields it reads without an
// overflow check.
void keep_only_atom_site(gemmi::cif::Block& block) {
  for (gemmi::cif::Item& item : block.items)
    if (!item.has_prefix("_atom_site.")) item.erase();
}

// gemmi reads these _atom_site columns as int by multiplying up digit by digit, which overflows
// (undefined behaviour) past nine digits; such a value gets an error naming it instead.
void require_small_atom_site_integers(gemmi::cif::Block& block, const std::string& source) {
  constexpr std::size_t max_digits = 9;
  for (const char* tag : {"_atom_site.id", "_atom_site.label_seq_id", "_atom_site.auth_seq_id",
                          "_atom_site.pdbx_formal_charge"}) {
    gemmi::cif::Column column = block.find_values(tag);
    for (int row = 0; row < column.length(); ++row) {
      const std::string& value = column[row];
      std::size_t start = value.find_first_not_of("+-");
      if (start == std::string::npos) continue;
      start = std::min(value.find_first_not_of('0', start), value.size());
      std::size_t end = start;
      while (end < value.size() && value[end] >= '0' && value[end] <= '9') ++end;
      if (end - start > max_digits)
        throw InputError(source + ": " + tag + " of atom " + std::to_string(row + 1) + " is '" + value +
                         "', too large a number (at most " + std::to_string(max_digits) + " digits)");
    }
  }
}

gemmi::Structure parse_mmcif(const std::string& text, const std::string& source) {
  return parse_with_gemmi(source, "mmCIF", [&] {
    gemmi::cif::Document document = gemmi::cif::read_memory(text.data(), text.size(), source.c_str());
    // A document without data blocks has no atoms; that is reported like any empty file.
    if (document.blocks.empty()) return gemmi::Structure();
    keep_only_atom_site(document.blocks.front());
    require_small_atom_site_integers(document.blocks.front(), source);
    gemmi::Structure structure = gemmi::make_structure(document);
    check_atom_site_columns(document.blocks.front(), structure, source);
    return structure;
  });
}

// Alternate conformations: each residue keeps its atoms without an altloc plus those of the one
// altloc whose summed occupancy in that residue is highest, so every atom appears once and in
// its most populated conformation. Ties go to the alphabetically first letter (usually A).
char preferred_altloc(const gemmi::Residue& residue) {
  std::map<char, double> occupancy_by_altloc;
  for (const gemmi::Atom& atom : residue.atoms)
    if (atom.has_altloc()) occupancy_by_altloc[atom.altloc] += atom.occ;
  char best = '\0';
  double best_occupancy = -std::numeric_limits<double>::infinity();
  for (const auto& [altloc, occupancy] : occupancy_by_altloc)
    if (occupancy > best_occupancy) {
      best = altloc;
      best_occupancy = occupancy;
    }
  return best;
}

std::string element_symbol(gemmi::Element element) {
  return element.elem == gemmi::El::X ? std::string() : std::string(element.uname());
}

Atom convert_atom(const gemmi::Atom& source, const gemmi::Residue& residue,
                  const gemmi::Chain& chain) {
  Atom atom;
  atom.position = Eigen::Vector3d(source.pos.x, source.pos.y, source.pos.z);
  atom.element = element_symbol(source.element);
  atom.name = source.name;
  atom.residue_name = residue.name;
  atom.residue_number = residue.seqid.num.has_value() ? residue.seqid.num.value : 0;
  atom.insertion_code = residue.seqid.icode;
  atom.chain = chain.name;
  atom.serial = source.serial;
  atom.hetero = residue.het_flag == 'H';
  return atom;
}

std::vector<Atom> atoms_of_model(const gemmi::Structure& structure, int model_number,
                                 const std::string& source) {
  if (structure.models.empty()) return {};  // no atom records at all
  if (static_cast<std::size_t>(model_number) > structure.models.size())
    throw InputError(source + ": " + model_count_problem(model_number, structure.models.size()));
  std::vector<Atom> atoms;
  for (const gemmi::Chain& chain : structure.models[model_number - 1].chains)
    for (const gemmi::Residue& residue : chain.residues) {
      const char altloc = preferred_altloc(residue);
      for (const gemmi::Atom& atom : residue.atoms)
        if (!atom.has_altloc() || atom.altloc == altloc)
          atoms.push_back(convert_atom(atom, residue, chain));
    }
  return atoms;
}

}  // namespace

std::vector<Atom> read_pdb_atoms(const std::string& text, const std::string& source, int model) {
  return atoms_of_model(parse_pdb(text, source), model, source);
}

std::vector<Atom> read_mmcif_atoms(const std::string& text, const std::string& source, int model) {
  return atoms_of_model(parse_mmcif(text, source), model, source);
}

}  // namespace molmesh
