# The mesher library: everything from structure file to meshes. It must not depend on deal.II;
# only the solver does. It uses the Gmsh SDK for .msh files.
add_library(molmesh_mesher STATIC
  core/atomic_file.cpp
  core/error.cpp
  core/gmsh_session.cpp
  core/memory_budget.cpp
  core/parallel.cpp
  core/text_file.cpp
  molecule/molecule.cpp
  molecule/coarse_grain.cpp
  molecule/radii.cpp
  molecule/gemmi_reader.cpp
  molecule/pqr_reader.cpp
  molecule/read_structure.cpp
  molecule/text_fields.cpp
  volume/atom_cell_index.cpp
  volume/characteristic_function.cpp
  volume/gaussian_density.cpp
  volume/grid_interpolation.cpp
  volume/grid_io.cpp
  volume/narrow_band_grid.cpp
  volume/regular_grid.cpp
  surface/dual_contouring.cpp
  surface/edge_flips.cpp
  surface/level_set_points.cpp
  surface/pinched_sheets.cpp
  surface/self_intersection.cpp
  surface/surface_flow.cpp
  surface/surface_io.cpp
  surface/triangle_mesh.cpp
  surface/valence_three.cpp
  surface/vertex_atoms.cpp
  octree/balanced_octree.cpp
  octree/manifold_labels.cpp
  octree/octree_mesher.cpp
  octree/vertex_placement.cpp
  scale/sphere_sampling.cpp
  scale/surface_error.cpp
  scale/select_c.cpp
  tetmesh/active_sites.cpp
  tetmesh/outer_sphere.cpp
  tetmesh/pattern_search.cpp
  tetmesh/radial_extension.cpp
  tetmesh/tet_mesh.cpp
  tetmesh/surface_quads.cpp
  tetmesh/uniform_refinement.cpp
  tetmesh/msh_reader.cpp
  tetmesh/tet_mesh_io.cpp
  tetmesh/tet_improvement.cpp
  tetmesh/mesh_parts.cpp
  tetmesh/cavity_remeshing.cpp
  tetmesh/tet_quality.cpp
  tetmesh/tetgen_mesher.cpp
  tetmesh/weld_vertices.cpp
)
target_include_directories(molmesh_mesher PUBLIC ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(molmesh_mesher
  PUBLIC Eigen3::Eigen Threads::Threads
  PRIVATE gemmi_headers ZLIB::ZLIB gmsh_sdk)
target_compile_options(molmesh_mesher PRIVATE ${MOLMESH_WARNINGS})
# TetGen 1.5 (Debian libtet1.5-dev) ships a shared library and one header, no CMake package.
# It is loaded at run time with dlopen (see tetmesh/tetgen_mesher.cpp: libgmsh exports a
# conflicting copy of TetGen's internals), so only its path is recorded here.
find_library(TETGEN_LIBRARY tet REQUIRED)
find_path(TETGEN_INCLUDE_DIR tetgen.h REQUIRED)
get_filename_component(TETGEN_LIBRARY_REAL ${TETGEN_LIBRARY} REALPATH)
target_include_directories(molmesh_mesher SYSTEM PRIVATE ${TETGEN_INCLUDE_DIR})
set_source_files_properties(tetmesh/tetgen_mesher.cpp PROPERTIES
  COMPILE_DEFINITIONS MOLMESH_TETGEN_LIBRARY="${TETGEN_LIBRARY_REAL}")
target_link_libraries(molmesh_mesher PRIVATE ${CMAKE_DL_LIBS})
