#include "mesher/molecule/read_structure.hpp"


#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <functional>
#include <gemmi/cif.hpp>
#include <gemmi/mmcif.hpp>
#include <gemmi/pdb.hpp>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string_view>

#include "mesher/core/error.hpp"
#include "mesher/core/text_file.hpp"
#include "mesher/molecule/radii.hpp"

namespace molmesh {

namespace {

// ---------------------------------------------------------------------------------------------
// Text helpers

std::string lower_case(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

std::string upper_case(std::string_view text) {
  std::string result(text);
  std::transform(result.begin(), result.end(), result.begin(),
                 [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  return result;
}

bool ends_with(std::string_view text, std::string_view suffix) {
  return text.size() >= suffix.size() &&
         text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

bool is_blank(char c) { return c == ' ' || c == '\t'; }

std::string_view trim(std::string_view text) {
  while (!text.empty() && is_blank(text.front())) text.remove_prefix(1);
  while (!text.empty() && is_blank(text.back())) text.remove_suffix(1);
  return text;
}

std::string plural(std::size_t count, const std::string& noun) {
  return std::to_string(count) + " " + noun + (count == 1 ? "" : "s");
}

std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t position = 0;
  while (position < line.size()) {
    while (position < line.size() && is_blank(line[position])) ++position;
    const std::size_t start = position;
    while (position < line.size() && !is_blank(line[position])) ++position;
    if (position > start) fields.push_back(line.substr(start, position - start));
  }
  return fields;
}

// Calls visit(line, line_number) for each line, numbered from 1, without the newline.
void for_each_line(std::string_view text,
                   const std::function<void(std::string_view, long)>& visit) {
  long number = 0;
  while (!text.empty()) {
    const std::size_t end = text.find('\n');
    visit(text.substr(0, end), ++number);
    if (end == std::string_view::npos) break;
    text.remove_prefix(end + 1);
  }
}

// std::from_chars is locale-independent, unlike strtod, but rejects a leading '+'.
std::optional<double> parse_number(std::string_view text) {
  text = trim(text);
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  double value = 0.0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || error != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return value;
}

// A finite number from a field of `file` at `line`, or a line_error naming the field.
double checked_number(std::string_view text, const std::string& field, const std::string& file,
                      long line) {
  const std::string shown(trim(text));
  const std::optional<double> value = parse_number(text);
  if (!value) throw line_error(file, line, field + " '" + shown + "' is not a number");
  if (!std::isfinite(*value))
    throw line_error(file, line, field + " '" + shown + "' is not finite");
  return *value;
}

// ---------------------------------------------------------------------------------------------
// PDB and mmCIF, through gemmi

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
  checked_number(line.substr(30, 8), "x coordinate", file, number);
  checked_number(line.substr(38, 8), "y coordinate", file, number);
  checked_number(line.substr(46, 8), "z coordinate", file, number);
  const std::string_view occupancy = line.substr(coordinates_end, 6);
  if (!trim(occupancy).empty()) checked_number(occupancy, "occupancy", file, number);
}

void validate_pdb_numbers(const std::string& text, const std::string& file) {
  for_each_line(text, [&](std::string_view line, long number) {
    if (is_pdb_atom_record(line)) validate_pdb_atom_line(line, file, number);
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
    throw InputError(source + ": cannot read as " + format + ": " + error.what());
  }
}

// Columns 79-80 of atom records hold the formal charge, which molmesh does not use, and which
// some processed files fill with other numbers (Docking Benchmark files put a counter in columns
// 77-80) that gemmi rejects. Cutting atom records after column 78 keeps those files readable.
std::string without_formal_charges(const std::string& text) {
  constexpr std::size_t formal_charge_start = 78;
  std::string result;
  result.reserve(text.size());
  for_each_line(text, [&](std::string_view line, long) {
    if (is_pdb_atom_record(line)) line = line.substr(0, formal_charge_start);
    result.append(line).append(1, '\n');
  });
  return result;
}

gemmi::Structure parse_pdb(const std::string& text, const std::string& source) {
  validate_pdb_numbers(text, source);
  const std::string atoms_without_charges = without_formal_charges(text);
  return parse_with_gemmi(source, "PDB",
                          [&] { return gemmi::read_pdb_string(atoms_without_charges, source); });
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

gemmi::Structure parse_mmcif(const std::string& text, const std::string& source) {
  return parse_with_gemmi(source, "mmCIF", [&] {
    const gemmi::cif::Document document =
        gemmi::cif::read_memory(text.data(), text.size(), source.c_str());
    // A document without data blocks has no atoms; that is reported like any empty file.
    if (document.blocks.empty()) return gemmi::Structure();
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

std::string model_count_problem(int requested, std::size_t available) {
  return "model " + std::to_string(requested) + " was requested but the file has only " +
         plural(available, "model");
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

// ---------------------------------------------------------------------------------------------
// PQR

// Ions whose two-letter symbol starts an atom name. Only trusted for HETATM records or when the
// residue is named like the atom ("CL" in residue "CL"), since "CA" in an amino acid is the
// alpha carbon, not calcium.
constexpr std::string_view two_letter_ions[] = {"CL", "NA", "ZN", "MG", "FE", "CA",
                                                "MN", "CU", "CO", "NI", "CD", "BR"};

// PQR has no element column, so the element comes from the atom name: its first letter after
// any leading digits ("1HB" is a hydrogen), or a two-letter ion symbol.
std::string element_from_atom_name(std::string_view name, std::string_view residue, bool hetero) {
  const std::string upper = upper_case(name);
  const std::size_t start = upper.find_first_not_of("0123456789");
  if (start == std::string::npos) return {};
  const std::string_view symbol = std::string_view(upper).substr(start);
  const bool may_be_ion = hetero || upper == upper_case(residue);
  for (std::string_view ion : two_letter_ions)
    if (may_be_ion && symbol.substr(0, 2) == ion) return std::string(ion);
  if (!std::isalpha(static_cast<unsigned char>(symbol.front()))) return {};
  return std::string(1, symbol.front());
}

std::optional<int> parse_integer(std::string_view text) {
  int value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || error != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return value;
}

// Residue numbers may carry an insertion code: "52A".
void parse_residue_number(std::string_view text, Atom& atom, const std::string& file, long line) {
  std::string_view number = text;
  char insertion_code = ' ';
  if (number.size() > 1 && std::isalpha(static_cast<unsigned char>(number.back()))) {
    insertion_code = number.back();
    number.remove_suffix(1);
  }
  const std::optional<int> value = parse_integer(number);
  if (!value)
    throw line_error(file, line,
                     "residue number '" + std::string(text) +
                         "' is not an integer (optionally followed by an insertion code)");
  atom.residue_number = *value;
  atom.insertion_code = insertion_code;
}

Atom parse_pqr_atom(const std::vector<std::string_view>& fields, const std::string& file,
                    long line) {
  // APBS writes no chain id (10 fields), pdb2pqr writes one after the residue name (11).
  if (fields.size() != 10 && fields.size() != 11)
    throw line_error(file, line,
                     "PQR atom record has " + std::to_string(fields.size()) +
                         " fields; expected 10 (record serial name residue resnum x y z "
                         "charge radius) or 11 (with a chain id after the residue name)");
  const bool has_chain = fields.size() == 11;
  const std::size_t numbers = has_chain ? 6 : 5;  // index of x

  Atom atom;
  atom.hetero = upper_case(fields[0]) == "HETATM";
  const std::optional<int> serial = parse_integer(fields[1]);
  if (!serial)
    throw line_error(file, line,
                     "atom serial number '" + std::string(fields[1]) + "' is not an integer");
  atom.serial = *serial;
  atom.name = std::string(fields[2]);
  atom.residue_name = std::string(fields[3]);
  if (has_chain) atom.chain = std::string(fields[4]);
  parse_residue_number(fields[numbers - 1], atom, file, line);
  atom.position = Eigen::Vector3d(checked_number(fields[numbers], "x coordinate", file, line),
                                  checked_number(fields[numbers + 1], "y coordinate", file, line),
                                  checked_number(fields[numbers + 2], "z coordinate", file, line));
  atom.charge = checked_number(fields[numbers + 3], "charge", file, line);
  atom.radius = checked_number(fields[numbers + 4], "radius", file, line);
  if (atom.radius < 0.0)
    throw line_error(file, line, "radius '" + std::string(fields[numbers + 4]) + "' is negative");
  atom.element = element_from_atom_name(atom.name, atom.residue_name, atom.hetero);
  return atom;
}

// Models are delimited as in PDB: MODEL ... ENDMDL. Atoms outside any MODEL record open a model
// of their own, so files without MODEL records are one model and trajectories that only write
// ENDMDL still split into frames. Every atom line is checked, whichever model it belongs to.
std::vector<Atom> parse_pqr(const std::string& text, const std::string& source, int model) {
  std::vector<Atom> atoms;
  int models_seen = 0;
  bool inside_model = false;
  for_each_line(text, [&](std::string_view line, long number) {
    const std::vector<std::string_view> fields = split_fields(line);
    if (fields.empty()) return;
    const std::string record = upper_case(fields[0]);
    if (record == "MODEL") {
      ++models_seen;
      inside_model = true;
    } else if (record == "ENDMDL") {
      inside_model = false;
    } else if (record == "ATOM" || record == "HETATM") {
      if (!inside_model) {
        ++models_seen;
        inside_model = true;
      }
      Atom atom = parse_pqr_atom(fields, source, number);
      if (models_seen == model) atoms.push_back(std::move(atom));
    }
  });
  if (models_seen > 0 && model > models_seen)
    throw InputError(source + ": " +
                     model_count_problem(model, static_cast<std::size_t>(models_seen)));
  return atoms;
}

// ---------------------------------------------------------------------------------------------
// Checks and filters common to all formats

// The parsers check what they read line by line; this catches what only shows after parsing
// (mmCIF "?" coordinates become NaN inside gemmi) and guards every format alike.
void check_atom_values(const Molecule& molecule) {
  for (const Atom& atom : molecule.atoms) {
    if (!atom.position.allFinite())
      throw InputError(molecule.source + ": " + describe_atom(atom) + " has a coordinate that is " +
                       "not a finite number");
    if (!std::isfinite(atom.charge))
      throw InputError(molecule.source + ": " + describe_atom(atom) + " has a non-finite charge");
    if (!(atom.radius >= 0.0) || !std::isfinite(atom.radius))
      throw InputError(molecule.source + ": " + describe_atom(atom) + " has an invalid radius " +
                       std::to_string(atom.radius));
  }
}

std::string join(const std::vector<std::string>& items, const char* separator) {
  std::string text;
  for (const std::string& item : items) text += (text.empty() ? "" : separator) + item;
  return text;
}

std::vector<std::string> chains_in_order(const std::vector<Atom>& atoms) {
  std::vector<std::string> chains;
  for (const Atom& atom : atoms)
    if (std::find(chains.begin(), chains.end(), atom.chain) == chains.end())
      chains.push_back(atom.chain);
  return chains;
}

void check_requested_chains_exist(const Molecule& molecule, const ReadOptions& options) {
  const std::vector<std::string> present = chains_in_order(molecule.atoms);
  for (const std::string& wanted : options.chains) {
    if (std::find(present.begin(), present.end(), wanted) != present.end()) continue;
    const bool unnamed = present.empty() || (present.size() == 1 && present.front().empty());
    throw InputError(
        molecule.source + ": chain '" + wanted + "' was requested but is not in " + "the file; " +
        (unnamed ? std::string("the file has no chain ids, so select no chains")
                 : "the file has chain" + std::string(present.size() > 1 ? "s " : " ") +
                       join(present, ", ")));
  }
}

bool is_filtered_out(const Atom& atom, const ReadOptions& options) {
  if (options.drop_water && is_water_residue(atom.residue_name)) return true;
  if (options.drop_hydrogens && is_hydrogen(atom)) return true;
  if (options.drop_hetatm && atom.hetero) return true;
  return !options.chains.empty() && std::find(options.chains.begin(), options.chains.end(),
                                              atom.chain) == options.chains.end();
}

std::vector<std::string> active_filters(const ReadOptions& options) {
  std::vector<std::string> filters;
  if (options.drop_water) filters.push_back("dropping water");
  if (options.drop_hydrogens) filters.push_back("dropping hydrogens");
  if (options.drop_hetatm) filters.push_back("dropping HETATM records");
  if (!options.chains.empty())
    filters.push_back(std::string("keeping only chain") + (options.chains.size() > 1 ? "s " : " ") +
                      join(options.chains, " "));
  return filters;
}

void apply_filters(Molecule& molecule, const ReadOptions& options) {
  std::vector<Atom>& atoms = molecule.atoms;
  atoms.erase(std::remove_if(atoms.begin(), atoms.end(),
                             [&](const Atom& atom) { return is_filtered_out(atom, options); }),
              atoms.end());
}

InputError no_atoms_error(const std::string& source, const ReadOptions& options,
                          std::size_t atoms_before_filters) {
  const std::string model =
      options.model == 1 ? std::string() : " in model " + std::to_string(options.model);
  if (atoms_before_filters == 0)
    return InputError(source + ": no atoms (the file has no ATOM or HETATM records" + model + ")");
  return InputError(source + ": no atoms (after " + join(active_filters(options), ", ") +
                    "; before them the file had " + plural(atoms_before_filters, "atom") + model +
                    "); relax the filters");
}

Molecule parse_structure(const std::string& text, const std::string& source, StructureFormat format,
                         int model) {
  Molecule molecule;
  molecule.source = source;
  switch (format) {
    case StructureFormat::pdb:
      molecule.atoms = atoms_of_model(parse_pdb(text, source), model, source);
      break;
    case StructureFormat::mmcif:
      molecule.atoms = atoms_of_model(parse_mmcif(text, source), model, source);
      break;
    case StructureFormat::pqr:
      molecule.atoms = parse_pqr(text, source, model);
      molecule.has_charges = true;
      molecule.radii_source = "file";
      break;
    case StructureFormat::automatic:
      break;
  }
  return molecule;
}

void assign_radii_for(Molecule& molecule) {
  try {
    assign_table_radii(molecule);
  } catch (const InputError& error) {
    throw InputError(molecule.source + ": " + error.what());
  }
}

}  // namespace

StructureFormat parse_structure_format(const std::string& name) {
  const std::string lower = lower_case(name);
  if (lower == "auto") return StructureFormat::automatic;
  if (lower == "pdb") return StructureFormat::pdb;
  if (lower == "pqr") return StructureFormat::pqr;
  if (lower == "mmcif" || lower == "cif") return StructureFormat::mmcif;
  throw InputError("unknown structure format '" + name + "'; use pdb, pqr, mmcif (or cif) or auto");
}

StructureFormat format_from_file_name(const std::string& path) {
  std::string name = lower_case(path);
  if (ends_with(name, ".gz")) name.resize(name.size() - 3);
  if (ends_with(name, ".pdb") || ends_with(name, ".ent")) return StructureFormat::pdb;
  if (ends_with(name, ".pqr")) return StructureFormat::pqr;
  if (ends_with(name, ".cif") || ends_with(name, ".mmcif")) return StructureFormat::mmcif;
  throw InputError(path +
                   ": cannot tell the structure format from the file name; name it "
                   ".pdb, .ent, .pqr, .cif or .mmcif (optionally followed by .gz), or give the "
                   "format with --format pdb|pqr|mmcif");
}

Molecule read_structure(const std::string& path, const ReadOptions& options) {
  const StructureFormat format =
      options.format == StructureFormat::automatic ? format_from_file_name(path) : options.format;
  return read_structure_from_text(read_text_file(path), path, format, options);
}

Molecule read_structure_from_text(const std::string& text, const std::string& source,
                                  StructureFormat format, const ReadOptions& options) {
  if (format == StructureFormat::automatic)
    throw InputError(source +
                     ": the structure format must be given explicitly for text that "
                     "does not come from a named file");
  if (options.model < 1)
    throw InputError(source + ": model numbers start at 1, not " + std::to_string(options.model));

  std::string canonical = text;
  normalize_line_endings(canonical);
  Molecule molecule = parse_structure(canonical, source, format, options.model);
  if (molecule.atoms.empty()) throw no_atoms_error(source, options, 0);
  check_atom_values(molecule);
  check_requested_chains_exist(molecule, options);

  const std::size_t atoms_before_filters = molecule.atoms.size();
  apply_filters(molecule, options);
  if (molecule.atoms.empty()) throw no_atoms_error(source, options, atoms_before_filters);

  // PQR files carry their own radii; the others take them from the table.
  if (format != StructureFormat::pqr) assign_radii_for(molecule);
  return molecule;
}

}  // namespace molmesh
