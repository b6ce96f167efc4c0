#pragma once
// Whole-file text input shared by every parser: plain or gzip-compressed files, with CRLF line
// endings turned into LF, so parsers see one canonical form.

#include <string>

namespace molmesh {

// Reads `path` whole, decompressing gzip input. Throws InputError naming the path when the file
// is missing, unreadable or a corrupt gzip stream.
std::string read_text_file(const std::string& path);

// The same without touching line endings, for files that may hold binary data.
std::string read_file_bytes(const std::string& path);

// Turns CRLF (and lone CR) line endings into LF, in place.
void normalize_line_endings(std::string& text);

}  // namespace molmesh
