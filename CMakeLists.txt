cmake_minimum_required(VERSION 3.21)
project(molmesh VERSION 0.1.0 LANGUAGES CXX)

# Release unless asked otherwise: the mesher is numerically heavy and debug builds are 10x slower.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

option(MOLMESH_BUILD_TESTS "Build the unit and integration tests" ON)
option(MOLMESH_BUILD_BENCHMARKS "Build the benchmarks" ON)

find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(ZLIB REQUIRED)

# gemmi 0.5 is header-only in Debian 12 and ships no CMake package.
find_path(GEMMI_INCLUDE_DIR gemmi/model.hpp REQUIRED)
add_library(gemmi_headers INTERFACE)
target_include_directories(gemmi_headers SYSTEM INTERFACE ${GEMMI_INCLUDE_DIR})
target_link_libraries(gemmi_headers INTERFACE ZLIB::ZLIB)

find_library(GMSH_LIBRARY gmsh REQUIRED)
find_path(GMSH_INCLUDE_DIR gmsh.h REQUIRED)
add_library(gmsh_sdk INTERFACE)
target_include_directories(gmsh_sdk SYSTEM INTERFACE ${GMSH_INCLUDE_DIR})
target_link_libraries(gmsh_sdk INTERFACE ${GMSH_LIBRARY})

# The static libraries go into the solver module (solver/solver_module.hpp) as well as into the
# executable, so they are position independent; without semantic interposition, which no one
# uses here, that costs no inlining.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
add_compile_options(-fno-semantic-interposition)

set(MOLMESH_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)

configure_file(mesher/core/version.hpp.in ${CMAKE_BINARY_DIR}/generated/molmesh_version.hpp @ONLY)

add_subdirectory(mesher)
add_subdirectory(report)
add_subdirectory(solver)
add_subdirectory(app)

if(MOLMESH_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

if(MOLMESH_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

# libFuzzer targets of every input parser: inert unless -DMOLMESH_FUZZERS=ON with clang (fuzz/README.md).
add_subdirectory(fuzz)
