# The deal.II steady-state Smoluchowski solver. deal.II is included only here, in the solver's
# translation units (and the solver's tests), so the rest of the build stays fast.
find_package(deal.II 9.4 REQUIRED HINTS ${DEAL_II_DIR} /usr/share/cmake/deal.II)
include(${DEAL_II_TARGET_CONFIG})  # defines the imported targets deal.ii and deal.ii.g

# deal.II's own set-up macro insists on owning the target's link line; this interface target
# carries the same include paths, definitions and libraries (release build).
add_library(molmesh_dealii INTERFACE)
target_include_directories(molmesh_dealii SYSTEM INTERFACE ${DEAL_II_INCLUDE_DIRS})
target_compile_definitions(molmesh_dealii INTERFACE ${DEAL_II_USER_DEFINITIONS} ${DEAL_II_USER_DEFINITIONS_RELEASE})
target_link_libraries(molmesh_dealii INTERFACE ${DEAL_II_TARGET_RELEASE})

# The potentials and the tagged-mesh view need no deal.II: the command line links them itself.
add_library(molmesh_potential STATIC
  electrostatic_potential.cpp
  tagged_mesh.cpp
)
target_include_directories(molmesh_potential PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(molmesh_potential PUBLIC molmesh_mesher)
target_compile_options(molmesh_potential PRIVATE ${MOLMESH_WARNINGS})

add_library(molmesh_solver STATIC
  smoluchowski.cpp
  run_parameters.cpp
  solvent_mesh.cpp
)
target_include_directories(molmesh_solver PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(molmesh_solver PUBLIC molmesh_potential molmesh_dealii PRIVATE gmsh_sdk)
target_compile_options(molmesh_solver PRIVATE ${MOLMESH_WARNINGS})

# The solver as the command line loads it, on first use (solver_module.hpp). It lands beside the
# executable in the build tree and in lib/molmesh of an installation, where the loader looks.
# Only its entry point is exported: the static libraries' symbols stay inside.
add_library(molmesh_solver_module MODULE solver_module.cpp)
target_link_libraries(molmesh_solver_module PRIVATE molmesh_solver)
target_compile_options(molmesh_solver_module PRIVATE ${MOLMESH_WARNINGS})
target_link_options(molmesh_solver_module PRIVATE -Wl,--exclude-libs,ALL -Wl,--no-undefined)
set_target_properties(molmesh_solver_module PROPERTIES
  OUTPUT_NAME molmesh_solver PREFIX ""
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/app)
install(TARGETS molmesh_solver_module LIBRARY DESTINATION lib/molmesh)
