#include "test_data.hpp"

#include <cctype>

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

std::vector<const char*> real_structure_names() {
  return {"mache.pqr", "1cid.pdb", "1crn.pdb", "1fas.cif", "1fsc_bm5_unbound_fas2.pdb", "1hel.pdb",
          "1i9b_achbp_apbs.pqr", "1j06_b_bm5_unbound_ache.pdb", "1mah_ache_apbs.pqr", "1mah_bm5_complex.pdb",
          "1mah_fas2_apbs.pqr", "1ubq.pdb", "2lzt_apbs.pqr", "4ins.pdb", "4jsv.pdb", "barnase_apbs.pqr",
          "barstar_apbs.pqr"};
}

std::string test_name_of(const std::string& file_name) {
  std::string name = file_name;
  for (char& c : name)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return name;
}

}  // namespace molmesh::testing
