add_executable(molmesh
  main.cpp
  mesh_command.cpp
  quality_command.cpp
  tet_mesh_report.cpp
  bench_command.cpp
  json_output.cpp
  model_options.cpp
  select_c_command.cpp
  solve_command.cpp
  solver_loader.cpp
  run_command.cpp
  rate_report.cpp
  report_images.cpp
  resource_usage.cpp
  structure_options.cpp
  surface_command.cpp
  surface_pipeline.cpp
  volume_pipeline.cpp
  volume_command.cpp
)
# The solver is not linked: it is a module loaded when a command solves (solver/solver_module.hpp).
target_link_libraries(molmesh PRIVATE molmesh_mesher molmesh_report molmesh_potential CLI11::CLI11 nlohmann_json::nlohmann_json
  ${CMAKE_DL_LIBS})
add_dependencies(molmesh molmesh_solver_module)
target_compile_options(molmesh PRIVATE ${MOLMESH_WARNINGS})
install(TARGETS molmesh RUNTIME DESTINATION bin)
