// PQR input: whitespace-separated atom records with charge and radius, as APBS and pdb2pqr
// write them.
//
// pdb2pqr writes its fields in PDB's columns, and large structures fill them: a chain id runs
// into a four-digit residue number ("A1000"), and a coordinate of -100 Å or less into the one
// before it ("-12.345-100.123"). Such glued fields are taken apart here, where APBS reads them.

#include "mesher/molecule/pqr_reader.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <optional>

#include "mesher/core/error.hpp"
#include "mesher/molecule/text_fields.hpp"

namespace molmesh {

using namespace text;

namespace {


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

// Whether `text` is a decimal number with a point, as PQR's coordinates, charges and radii are.
bool is_decimal_number(std::string_view text) {
  if (!text.empty() && (text.front() == '-' || text.front() == '+')) text.remove_prefix(1);
  const std::size_t point = text.find('.');
  if (point == std::string_view::npos || text.size() < 2) return false;
  const auto all_digits = [](std::string_view part) {
    return std::all_of(part.begin(), part.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); });
  };
  return all_digits(text.substr(0, point)) && all_digits(text.substr(point + 1));
}

// Splits fields that are decimal numbers glued by their minus signs ("-12.345-100.123"), where
// every piece is such a number; other fields stay as they are. Pieces go straight into the output
// and are taken back if the field is no such glue, so a line allocates nothing per field.
std::vector<std::string_view> unglued_numbers(const std::vector<std::string_view>& fields) {
  std::vector<std::string_view> out;
  out.reserve(fields.size());
  for (const std::string_view field : fields) {
    const std::size_t first_piece = out.size();
    std::size_t begin = 0;
    for (std::size_t i = 1; i < field.size(); ++i)
      if (field[i] == '-' && std::isdigit(static_cast<unsigned char>(field[i - 1]))) {
        out.push_back(field.substr(begin, i - begin));
        begin = i;
      }
    out.push_back(field.substr(begin));
    const bool glued = out.size() - first_piece > 1 &&
                       std::all_of(out.begin() + std::ptrdiff_t(first_piece), out.end(), is_decimal_number);
    if (!glued) {
      out.resize(first_piece);
      out.push_back(field);
    }
  }
  return out;
}

// The length of a chain id glued to the residue number that follows it ("A1000", "AB12C"): its
// leading letters where digits follow them, else 0.
std::size_t glued_chain_length(std::string_view field) {
  std::size_t letters = 0;
  while (letters < field.size() && std::isalpha(static_cast<unsigned char>(field[letters]))) ++letters;
  return letters > 0 && letters < field.size() && std::isdigit(static_cast<unsigned char>(field[letters])) ? letters : 0;
}

Atom parse_pqr_atom(const std::vector<std::string_view>& line_fields, const std::string& file, long line) {
  std::vector<std::string_view> fields = unglued_numbers(line_fields);
  if (fields.size() == 10) {
    if (const std::size_t chain = glued_chain_length(fields[4]); chain > 0) {
      const std::string_view glued = fields[4];
      fields[4] = glued.substr(0, chain);
      fields.insert(fields.begin() + 5, glued.substr(chain));
    }
  }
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
}  // namespace

std::vector<Atom> read_pqr_atoms(const std::string& text, const std::string& source, int model) {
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

}  // namespace molmesh
