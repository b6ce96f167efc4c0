#pragma once
// What every fuzz target shares: the input bytes as a file, for parsers that take a path as the
// command line does, and the one rule they check. A parser may accept an input or reject it with
// InputError naming the file at fault; any other exception, or an InputError that leaves the
// user guessing which file it is about, is a finding. Findings abort, so libFuzzer saves the
// input that caused them.

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <string>

#include "mesher/core/error.hpp"

namespace molmesh::fuzz {

[[noreturn]] inline void report_finding(const std::string& what) {
  std::fprintf(stderr, "\n==== molmesh fuzz finding: %s\n", what.c_str());
  std::abort();
}

// One temporary file per process, rewritten for every input. The extension matters where the
// reader picks the format from the name (Gmsh does).
class InputFile {
 public:
  explicit InputFile(const std::string& extension) {
    const char* directory = std::getenv("TMPDIR");
    path_ = std::string(directory && *directory ? directory : "/tmp") + "/molmesh-fuzz-" +
            std::to_string(::getpid()) + extension;
  }
  ~InputFile() { std::remove(path_.c_str()); }
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  const std::string& write(const std::uint8_t* data, std::size_t size) {
    std::ofstream out(path_, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
    if (!out) report_finding("cannot write the fuzz input to " + path_ + " (disk full?)");
    return path_;
  }

 private:
  std::string path_;
};

// With MOLMESH_FUZZ_VERBOSE set, each input's outcome is printed: running a fuzzer on a file
// then shows what the parser made of it.
inline void tell(const std::string& outcome) {
  static const bool verbose = std::getenv("MOLMESH_FUZZ_VERBOSE") != nullptr;
  if (verbose) std::fprintf(stderr, "%s\n", outcome.c_str());
}

// Runs `parse`, letting through only InputError whose message names `path`.
template <typename Parse>
void expect_result_or_input_error(const std::string& path, Parse&& parse) {
  try {
    parse();
    tell("accepted");
  } catch (const InputError& error) {
    const std::string message = error.what();
    tell("InputError: " + message);
    if (message.find(path) == std::string::npos)
      report_finding("InputError that does not name the file: " + message);
  } catch (const std::exception& error) {
    report_finding(std::string("exception other than InputError: ") + error.what());
  } catch (...) {
    report_finding("exception of a type not derived from std::exception");
  }
}

}  // namespace molmesh::fuzz
