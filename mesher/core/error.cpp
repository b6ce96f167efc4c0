#include "mesher/core/error.hpp"

namespace molmesh {

InputError line_error(const std::string& file, long line, const std::string& problem) {
  return InputError(file + ":" + std::to_string(line) + ": " + problem);
}

}  // namespace molmesh
