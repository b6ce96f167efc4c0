// libFuzzer target: the PQR reader, as `molmesh ... --format pqr` reads a file.

#include "fuzz/structure_target.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  molmesh::fuzz::fuzz_structure(data, size, molmesh::StructureFormat::pqr, ".pqr");
  return 0;
}
