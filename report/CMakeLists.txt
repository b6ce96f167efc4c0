# Reports a person looks at rather than reads: PNG images of the molecular surface, of a cut
# through the volume mesh, of quality histograms and of rate plots, drawn with cairo. Cairo stays
# inside this library's sources; its headers take meshes and numbers only.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET GLOBAL cairo)
add_library(molmesh_report STATIC
  cairo_canvas.cpp
  mesh_cut_image.cpp
  plots.cpp
  surface_image.cpp
)
target_link_libraries(molmesh_report PUBLIC molmesh_mesher PRIVATE PkgConfig::CAIRO)
target_compile_options(molmesh_report PRIVATE ${MOLMESH_WARNINGS})
