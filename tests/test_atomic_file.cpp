#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>

#include "mesher/core/atomic_file.hpp"
#include "mesher/core/error.hpp"

namespace molmesh {
namespace {

namespace fs = std::filesystem;

// A fresh, empty directory for one test.
fs::path empty_directory(const std::string& name) {
  const fs::path directory = fs::temp_directory_path() / ("molmesh_atomic_" + name);
  fs::remove_all(directory);
  fs::create_directories(directory);
  return directory;
}

std::string contents(const fs::path& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::size_t files_in(const fs::path& directory) {
  return std::size_t(std::distance(fs::directory_iterator(directory), fs::directory_iterator()));
}

TEST(AtomicFile, AFailedWriteLeavesTheOldFileAndNoTemporary) {
  const fs::path directory = empty_directory("failed"), path = directory / "out.txt";
  write_file_atomically(path.string(), [](std::ostream& out) { out << "first"; });
  EXPECT_THROW(write_file_atomically(path.string(),
                                     [](std::ostream& out) {
                                       out << "half";
                                       throw std::runtime_error("stopped");
                                     }),
               std::runtime_error);
  EXPECT_EQ(contents(path), "first");
  EXPECT_EQ(files_in(directory), 1u);
  fs::remove_all(directory);
}

TEST(StagedFile, AppearsOnlyWhenCommittedAndIsRemovedOtherwise) {
  const fs::path directory = empty_directory("staged"), path = directory / "mesh.msh";
  {
    StagedFile staged(path.string());
    std::ofstream(staged.temporary_path()) << "checked";
    EXPECT_FALSE(fs::exists(path));
    staged.commit();
  }
  EXPECT_EQ(contents(path), "checked");
  EXPECT_EQ(files_in(directory), 1u);
  {
    StagedFile staged(path.string());
    std::ofstream(staged.temporary_path()) << "failed its checks";
    EXPECT_EQ(files_in(directory), 2u);
  }  // never committed: the checks failed
  EXPECT_EQ(contents(path), "checked");
  EXPECT_EQ(files_in(directory), 1u);
  {
    StagedFile staged((directory / "missing" / "mesh.msh").string());
    EXPECT_THROW(staged.commit(), InputError);  // nothing was written where it points
  }
  fs::remove_all(directory);
}

}  // namespace
}  // namespace molmesh
