#pragma once
// Output files appear whole or not at all: content goes to a temporary file in the target's
// directory, which is renamed over the target only once it is completely written.

#include <functional>
#include <ostream>
#include <string>

namespace molmesh {

// Writes `path` through `write`, atomically. Throws InputError (naming the path) when the file
// cannot be created or written; the target is then left untouched.
void write_file_atomically(const std::string& path, const std::function<void(std::ostream&)>& write);

}  // namespace molmesh
