// libFuzzer target: the mmCIF reader, as `molmesh ... --format mmcif` reads a file.

#include "fuzz/structure_target.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  molmesh::fuzz::fuzz_structure(data, size, molmesh::StructureFormat::mmcif, ".cif");
  return 0;
}
