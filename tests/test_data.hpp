#pragma once
// Locating real test structures, which live outside the repository.

#include <string>
#include <vector>

namespace molmesh::testing {

// Path of a file in the shared structure folder, or "" when it is absent.
std::string shared_structure(const std::string& file_name);

// Path of a file under the APBS example folder (e.g. "misc/mache.pqr"), or "" when absent.
std::string apbs_example(const std::string& relative_path);

// A named real structure: "mache.pqr" from the APBS examples, anything else from the shared
// structure folder; "" when absent.
std::string structure_path(const std::string& name);

// mache.pqr and every structure of the shared set, by file name: the structures tests run on.
std::vector<const char*> real_structure_names();

// A test name made of a file name's letters and digits ("4jsv.pdb" -> "4jsv_pdb").
std::string test_name_of(const std::string& file_name);

// A fresh empty directory for a test's own files.
std::string scratch_directory(const std::string& test_name);

}  // namespace molmesh::testing

// Skips the current test with a clear message when a data file is missing.
#define MOLMESH_REQUIRE_FILE(path, what)                                             \
  do {                                                                               \
    if ((path).empty()) GTEST_SKIP() << "test data not found: " << (what)           \
                                     << " (install Debian package apbs, or provide " \
                                        "../shared/data/pdb)";                       \
  } while (0)
