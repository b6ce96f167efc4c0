// Small text utilities shared by the structure readers.

#include "mesher/molecule/text_fields.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>

#include "mesher/core/error.hpp"

namespace molmesh::text {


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

void reject_nul_bytes(std::string_view text, const std::string& file, const std::string& format) {
  const std::size_t nul = text.find('\0');
  if (nul == std::string_view::npos) return;
  const long line = 1 + long(std::count(text.begin(), text.begin() + std::ptrdiff_t(nul), '\n'));
  throw line_error(file, line,
                   "holds a NUL byte; " + format + " files are plain text (is this a binary file, or not " +
                       format + "? If it is in another format, give that with --format)");
}

std::string model_count_problem(int requested, std::size_t available) {
  return "model " + std::to_string(requested) + " was requested but the file has only " +
         plural(available, "model");
}

}  // namespace molmesh::text
