#pragma once
// The one exception type molmesh throws for bad input or impossible parameters. Its message is
// written for the user: it names the problem (file and line where there is one) and the fix.

#include <stdexcept>
#include <string>

namespace molmesh {

class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Error about a line of a file: "FILE:LINE: PROBLEM".
InputError line_error(const std::string& file, long line, const std::string& problem);

}  // namespace molmesh
