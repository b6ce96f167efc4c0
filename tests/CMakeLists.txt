include(GoogleTest)

# Real structures live outside the repository; tests skip with a message where they are absent.
set(MOLMESH_TEST_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data/pdb" CACHE PATH
    "Folder of real PDB/PQR/mmCIF test structures")
set(MOLMESH_APBS_EXAMPLES_DIR "/usr/share/apbs/examples" CACHE PATH
    "APBS example folder (Debian package apbs)")

function(molmesh_add_test name)
  add_executable(${name} ${name}.cpp test_data.cpp)
  target_link_libraries(${name} PRIVATE molmesh_mesher gmsh_sdk GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    MOLMESH_TEST_DATA_DIR="${MOLMESH_TEST_DATA_DIR}"
    MOLMESH_APBS_EXAMPLES_DIR="${MOLMESH_APBS_EXAMPLES_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

molmesh_add_test(test_molecule_io)
molmesh_add_test(test_coarse_grain)
molmesh_add_test(test_gaussian_density)
molmesh_add_test(test_characteristic_function)
molmesh_add_test(test_grid_io)
molmesh_add_test(test_surface_error)
molmesh_add_test(test_parallel)
molmesh_add_test(test_atomic_file)
molmesh_add_test(test_dual_contouring)
molmesh_add_test(test_adaptive_contouring)
molmesh_add_test(test_surface_repairs)
molmesh_add_test(test_surface_flow)
molmesh_add_test(test_sas_area)
molmesh_add_test(test_tet_mesh)
molmesh_add_test(test_tet_improvement)
molmesh_add_test(test_octree_mesher)
molmesh_add_test(test_vertex_placement)
molmesh_add_test(test_cavity_remeshing)
molmesh_add_test(test_mesh_parts)
molmesh_add_test(test_memory_budget)
molmesh_add_test(test_report)
target_link_libraries(test_report PRIVATE molmesh_report PkgConfig::CAIRO)

# The command-line front end, run as a user would.
add_test(NAME cli_help COMMAND molmesh --help)
add_test(NAME cli_version COMMAND molmesh --version)
set_tests_properties(cli_version PROPERTIES PASS_REGULAR_EXPRESSION "${PROJECT_VERSION}")
add_test(NAME cli_bad_input COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_bad_input.sh $<TARGET_FILE:molmesh>)
# A mesh that would not fit is refused before any work, with the estimate, on both meshers.
add_test(NAME cli_memory_budget COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_memory_budget.sh $<TARGET_FILE:molmesh>
                                        ${MOLMESH_APBS_EXAMPLES_DIR}/misc/mache.pqr)
# --max-volume bounds TetGen's tetrahedra.
add_test(NAME cli_max_volume COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_max_volume.sh $<TARGET_FILE:molmesh>
                                     ${MOLMESH_APBS_EXAMPLES_DIR}/misc/mache.pqr)
# An adaptive surface with a refinement region, meshed: fewer vertices, the uniform path's quality.
add_test(NAME cli_adaptive_mesh COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_adaptive_mesh.sh $<TARGET_FILE:molmesh>
                                        ${MOLMESH_APBS_EXAMPLES_DIR}/misc/mache.pqr)
set_tests_properties(cli_adaptive_mesh PROPERTIES TIMEOUT 300)
# molmesh mesh --volume-mesher paper: the octree's mesh of mAChE, thread independence and quality.
add_test(NAME cli_paper_mesh COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_paper_mesh.sh $<TARGET_FILE:molmesh>
                                     ${MOLMESH_APBS_EXAMPLES_DIR}/misc/mache.pqr)
set_tests_properties(cli_paper_mesh PROPERTIES TIMEOUT 300)
# The paper path with and without --exact-surface where the surface is thinner than a cell.
add_test(NAME cli_exact_surface COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_exact_surface.sh $<TARGET_FILE:molmesh>
                                        ${MOLMESH_TEST_DATA_DIR}/2lzt_apbs.pqr)
set_tests_properties(cli_exact_surface PROPERTIES TIMEOUT 300)
# The TetGen path with and without --exact-surface where the surface folds over a short edge.
add_test(NAME cli_tetgen_give_way COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_tetgen_give_way.sh $<TARGET_FILE:molmesh>
                                          ${MOLMESH_APBS_EXAMPLES_DIR}/pka-lig/bx6_7_apo_apbs.pqr)
set_tests_properties(cli_tetgen_give_way PROPERTIES TIMEOUT 300)
# molmesh run end to end: sphere.prm and coulomb.prm against the closed forms, and bad parameter files.
add_test(NAME run_end_to_end COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_run_end_to_end.sh $<TARGET_FILE:molmesh>
                                     ${PROJECT_SOURCE_DIR}/parameters)
set_tests_properties(run_end_to_end PROPERTIES TIMEOUT 300)

# Solver tests include deal.II; they link the solver library and the Gmsh SDK.
function(molmesh_add_solver_test name)
  add_executable(${name} ${name}.cpp test_data.cpp shell_meshes.cpp)
  target_link_libraries(${name} PRIVATE molmesh_solver gmsh_sdk GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    MOLMESH_TEST_DATA_DIR="${MOLMESH_TEST_DATA_DIR}" MOLMESH_APBS_EXAMPLES_DIR="${MOLMESH_APBS_EXAMPLES_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

molmesh_add_solver_test(test_solvent_mesh)
molmesh_add_solver_test(test_smoluchowski)

# The distributed solver on two MPI ranks gives the serial rate.
find_program(MOLMESH_MPIEXEC NAMES mpiexec mpirun)
if(MOLMESH_MPIEXEC)
  add_test(NAME smoluchowski_two_mpi_ranks
           COMMAND ${MOLMESH_MPIEXEC} --oversubscribe -np 2 $<TARGET_FILE:test_smoluchowski>
                   --gtest_filter=SmoluchowskiMpi.*)
  set_tests_properties(smoluchowski_two_mpi_ranks PROPERTIES TIMEOUT 180
                       ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
  # The same through the command line and its solver module.
  add_test(NAME cli_solve_two_mpi_ranks
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_solve_mpi.sh $<TARGET_FILE:molmesh> ${MOLMESH_MPIEXEC}
                   ${PROJECT_SOURCE_DIR}/parameters/sphere.prm)
  set_tests_properties(cli_solve_two_mpi_ranks PROPERTIES TIMEOUT 300)
endif()

# Truncated, binary and degenerate structures: a clear error or a valid mesh, never a crash or hang.
add_test(NAME cli_hard_inputs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_hard_inputs.sh $<TARGET_FILE:molmesh>)
set_tests_properties(cli_hard_inputs PROPERTIES TIMEOUT 600)
