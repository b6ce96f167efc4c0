#include "test_data.hpp"

#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

namespace molmesh::testing {

namespace fs = std::filesystem;

static std::string existing(const fs::path& path) {
  return fs::is_regular_file(path) ? path.string() : std::string();
}

std::string shared_structure(const std::string& file_name) {
  return existing(fs::path(MOLMESH_TEST_DATA_DIR) / file_name);
}

std::string apbs_example(const std::string& relative_path) {
  return existing(fs::path(MOLMESH_APBS_EXAMPLES_DIR) / relative_path);
}

std::string structure_path(const std::string& name) {
  return name == "mache.pqr" ? apbs_example("misc/mache.pqr") : shared_structure(name);
}

namespace {

// ctest runs each test in a process of its own, several at once: a folder per process keeps one
// from removing another's files. They are removed when the process ends.
class ScratchFolders {
 public:
  ~ScratchFolders() {
    for (const fs::path& dir : folders_) {
      std::error_code ignored;
      fs::remove_all(dir, ignored);
    }
  }
  void add(const fs::path& dir) { folders_.push_back(dir); }

 private:
  std::vector<fs::path> folders_;
};

ScratchFolders scratch_folders;

}  // namespace

std::string scratch_directory(const std::string& test_name) {
  const fs::path dir =
      fs::temp_directory_path() / ("molmesh-test-" + test_name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  scratch_folders.add(dir);
  return dir.string();
}

}  // namespace molmesh::testing
