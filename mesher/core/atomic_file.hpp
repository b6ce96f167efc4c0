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

// A file written under a temporary name beside `path`, moved over `path` by commit() and removed
// if never committed: for an output written while the checks that decide whether it may appear
// are still running.
class StagedFile {
 public:
  explicit StagedFile(std::string path);
  StagedFile(const StagedFile&) = delete;
  StagedFile& operator=(const StagedFile&) = delete;
  ~StagedFile();
  // Where the file goes, and where to write its content meanwhile.
  const std::string& path() const { return path_; }
  const std::string& temporary_path() const { return temporary_; }
  // Calls write(temporary_path()). An InputError it throws is thrown again naming path() where it
  // named the temporary file, which the user never sees.
  void write(const std::function<void(const std::string& temporary)>& write) const;
  // Moves the written file into place; throws InputError (naming the path) if that fails.
  void commit();

 private:
  std::string path_, temporary_;
  bool committed_ = false;
};

}  // namespace molmesh
