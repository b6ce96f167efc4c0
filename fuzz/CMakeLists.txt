# libFuzzer targets, one per input parser (see README.md). They need clang: the parser sources
# are compiled a second time here with the fuzzer and sanitizer instrumentation, so the rest of
# the build (gcc or clang) stays uninstrumented. Build them with
#   CC=clang-14 CXX=clang++-14 cmake -S . -B build-fuzz -DMOLMESH_FUZZERS=ON
#   cmake --build build-fuzz --target molmesh_fuzzers && (cd build-fuzz && ctest -L fuzz)
option(MOLMESH_FUZZERS "Build the libFuzzer targets of fuzz/ (needs clang with libFuzzer)" OFF)
set(MOLMESH_FUZZ_SECONDS 20 CACHE STRING "Length of each fuzzer's ctest smoke run, seconds")
if(NOT MOLMESH_FUZZERS)
  return()
endif()

# Where the seed corpora come from; they are made afresh from these files for every run.
if(NOT DEFINED MOLMESH_TEST_DATA_DIR)
  set(MOLMESH_TEST_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data/pdb")
endif()
if(NOT DEFINED MOLMESH_APBS_EXAMPLES_DIR)
  set(MOLMESH_APBS_EXAMPLES_DIR "/usr/share/apbs/examples")
endif()
set(MOLMESH_FUZZ_SEED_MOLMESH "" CACHE FILEPATH
    "Optional molmesh executable (e.g. of the normal build) that adds its own .msh, .dx and .prm output to the seeds")

include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_FLAGS "-fsanitize=fuzzer")
check_cxx_source_compiles(
  "#include <cstddef>\n#include <cstdint>\nextern \"C\" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }"
  MOLMESH_HAVE_LIBFUZZER)
unset(CMAKE_REQUIRED_FLAGS)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang" OR NOT MOLMESH_HAVE_LIBFUZZER)
  set(reason "the fuzzers need clang with libFuzzer (Debian: clang-14 libclang-rt-14-dev); configure a separate build directory with CC=clang-14 CXX=clang++-14 -DMOLMESH_FUZZERS=ON")
  message(WARNING "MOLMESH_FUZZERS is ON but ${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION} cannot build them: ${reason}")
  add_test(NAME fuzz_skipped COMMAND ${CMAKE_COMMAND} -E echo "fuzzers skipped: ${reason}")
  set_tests_properties(fuzz_skipped PROPERTIES LABELS fuzz SKIP_REGULAR_EXPRESSION "fuzzers skipped")
  return()
endif()

# Every sanitizer report ends the run, except that shift-base reports pass through the
# suppression list (ubsan.supp) first: the runtime consults it only for recoverable checks.
set(fuzz_sanitizers -fsanitize=address,undefined -fno-sanitize-recover=all -fsanitize-recover=shift-base)
set(fuzz_compile_options -fsanitize=fuzzer-no-link ${fuzz_sanitizers} -fno-omit-frame-pointer -g -O1)

# The parsers and what they need, instrumented. Kept apart from deal.II, whose translation units
# are slow to compile, so the structure and map fuzzers build quickly.
add_library(molmesh_fuzz_parsers STATIC
  ${PROJECT_SOURCE_DIR}/mesher/core/atomic_file.cpp
  ${PROJECT_SOURCE_DIR}/mesher/core/error.cpp
  ${PROJECT_SOURCE_DIR}/mesher/core/parallel.cpp
  ${PROJECT_SOURCE_DIR}/mesher/core/text_file.cpp
  ${PROJECT_SOURCE_DIR}/mesher/molecule/coarse_grain.cpp
  ${PROJECT_SOURCE_DIR}/mesher/molecule/gemmi_reader.cpp
  ${PROJECT_SOURCE_DIR}/mesher/molecule/molecule.cpp
  ${PROJECT_SOURCE_DIR}/mesher/molecule/pqr_reader.cpp
  ${PROJECT_SOURCE_DIR}/mesher/molecule/radii.cpp
  ${PROJECT_SOURCE_DIR}/mesher/molecule/read_structure.cpp
  ${PROJECT_SOURCE_DIR}/mesher/molecule/text_fields.cpp
  ${PROJECT_SOURCE_DIR}/mesher/tetmesh/msh_reader.cpp
  ${PROJECT_SOURCE_DIR}/mesher/volume/grid_io.cpp
  ${PROJECT_SOURCE_DIR}/mesher/volume/regular_grid.cpp
  ${PROJECT_SOURCE_DIR}/solver/electrostatic_potential.cpp
)
target_include_directories(molmesh_fuzz_parsers PUBLIC ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(molmesh_fuzz_parsers PUBLIC Eigen3::Eigen Threads::Threads gemmi_headers ZLIB::ZLIB)
target_compile_options(molmesh_fuzz_parsers PRIVATE ${fuzz_compile_options} ${MOLMESH_WARNINGS})

# The solvent-mesh import builds a TetMesh and orders it (tetmesh/uniform_refinement).
add_library(molmesh_fuzz_solver_parsers STATIC
  ${PROJECT_SOURCE_DIR}/mesher/surface/triangle_mesh.cpp
  ${PROJECT_SOURCE_DIR}/mesher/tetmesh/tet_mesh.cpp
  ${PROJECT_SOURCE_DIR}/mesher/tetmesh/uniform_refinement.cpp
  ${PROJECT_SOURCE_DIR}/solver/run_parameters.cpp
  ${PROJECT_SOURCE_DIR}/solver/solvent_mesh.cpp
)
target_link_libraries(molmesh_fuzz_solver_parsers PUBLIC molmesh_fuzz_parsers molmesh_dealii)
target_compile_options(molmesh_fuzz_solver_parsers PRIVATE ${fuzz_compile_options} ${MOLMESH_WARNINGS})

add_custom_target(molmesh_fuzzers)

# molmesh_add_fuzzer(NAME SEED_KIND LIBRARY): fuzz_NAME.cpp, and its smoke run as a ctest test.
function(molmesh_add_fuzzer name kind library)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE ${library})
  target_compile_options(fuzz_${name} PRIVATE ${fuzz_compile_options} ${MOLMESH_WARNINGS})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer ${fuzz_sanitizers})
  add_dependencies(molmesh_fuzzers fuzz_${name})
  add_test(NAME fuzz_${name}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.sh $<TARGET_FILE:fuzz_${name}> ${kind}
                   ${MOLMESH_FUZZ_SECONDS})
  set_tests_properties(fuzz_${name} PROPERTIES
    LABELS fuzz
    TIMEOUT 300
    ENVIRONMENT "MOLMESH_TEST_DATA_DIR=${MOLMESH_TEST_DATA_DIR};MOLMESH_APBS_EXAMPLES_DIR=${MOLMESH_APBS_EXAMPLES_DIR};MOLMESH_PARAMETERS_DIR=${PROJECT_SOURCE_DIR}/parameters;MOLMESH_FUZZ_SEED_MOLMESH=${MOLMESH_FUZZ_SEED_MOLMESH}")
endfunction()

molmesh_add_fuzzer(pdb pdb molmesh_fuzz_parsers)
molmesh_add_fuzzer(mmcif mmcif molmesh_fuzz_parsers)
molmesh_add_fuzzer(pqr pqr molmesh_fuzz_parsers)
molmesh_add_fuzzer(dx dx molmesh_fuzz_parsers)
molmesh_add_fuzzer(msh msh molmesh_fuzz_solver_parsers)
molmesh_add_fuzzer(prm prm molmesh_fuzz_solver_parsers)
