// libFuzzer target: `molmesh run FILE.prm` parameter files (deal.II ParameterHandler syntax).

#include "fuzz/fuzz_input.hpp"
#include "solver/run_parameters.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static molmesh::fuzz::InputFile file(".prm");
  const std::string& path = file.write(data, size);
  molmesh::fuzz::expect_result_or_input_error(path, [&] { molmesh::read_run_parameters(path); });
  return 0;
}
