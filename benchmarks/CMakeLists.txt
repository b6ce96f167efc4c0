# Benchmarks run through `molmesh bench`; this target runs the standard set and prints figures.
add_custom_target(bench
  COMMAND molmesh bench /usr/share/apbs/examples/misc/mache.pqr
          ${PROJECT_SOURCE_DIR}/../shared/data/pdb/4jsv.pdb --threads 1 2
  DEPENDS molmesh
  USES_TERMINAL
  COMMENT "Grid-evaluation throughput (see README, Benchmarks)")
