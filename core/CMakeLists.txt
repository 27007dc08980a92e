# The ground floor (docs/design.md §1): status and errors, options, seeded
# random streams, spaces, atomic files, trajectories, angles, statistics, the
# discrete Riccati solver.
# Depends on Eigen alone.
add_library(demogym_core STATIC
  status.cc
  endpoint.cc
  options.cc
  spaces.cc
  random.cc
  files.cc
  statistics.cc
  riccati.cc)
demogym_target_defaults(demogym_core)
target_link_libraries(demogym_core PUBLIC Eigen3::Eigen)
# the bootstrap's intervals are the same bytes as the Python twin's: no fused
# multiply-adds (core/statistics.h)
set_source_files_properties(statistics.cc PROPERTIES COMPILE_OPTIONS -ffp-contract=off)

# CurveZMQ key files and keys (core/curve_keys.h), shared by the server, the
# C++ client and the CLI: a library of its own, so that demogym_core stays
# Eigen alone; it links libzmq for the key functions.
add_library(demogym_curve_keys STATIC curve_keys.cc)
demogym_target_defaults(demogym_curve_keys)
target_link_libraries(demogym_curve_keys PUBLIC demogym_core PRIVATE cppzmq)
