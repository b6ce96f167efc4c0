#pragma once
// Small text utilities shared by the structure readers (internal to mesher/molecule).

#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace molmesh::text {

std::string lower_case(std::string text);
std::string upper_case(std::string_view text);
bool ends_with(std::string_view text, std::string_view suffix);
bool is_blank(char c);
std::string_view trim(std::string_view text);
std::string plural(std::size_t count, const std::string& noun);
std::vector<std::string_view> split_fields(std::string_view line);

// Calls visit(line, line_number) for each line, numbered from 1, without the newline.
void for_each_line(std::string_view text, const std::function<void(std::string_view, long)>& visit);

// A number, parsed without regard to the locale; nullopt unless the whole field is one.
std::optional<double> parse_number(std::string_view text);

// A finite number from a field of `file` at `line`, or a line_error naming the field.
double checked_number(std::string_view text, const std::string& field, const std::string& file,
                      long line);

// Throws a line_error at the first NUL byte of `text`, which no text file holds: the file is
// binary, or not a `format` file at all.
void reject_nul_bytes(std::string_view text, const std::string& file, const std::string& format);

// "model 3 was requested but the file has only 2 models".
std::string model_count_problem(int requested, std::size_t available);

}  // namespace molmesh::text
