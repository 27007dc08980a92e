# The benchmark suites' files and their shipped baseline archives embedded
# into the binary (experiments/benchmark/suite.h, archive.h); the commit the
# build was configured at, for summary.md when git is not at hand.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/benchmark/imitation_v1.json DEMOGYM_SUITE_IMITATION_V1)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/benchmark/baselines/imitation-v1.json
  DEMOGYM_BASELINE_IMITATION_V1)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/benchmark/imitation_v1.json
  ${CMAKE_CURRENT_SOURCE_DIR}/benchmark/baselines/imitation-v1.json)
execute_process(COMMAND git rev-parse HEAD WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
  OUTPUT_VARIABLE DEMOGYM_BUILD_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT DEMOGYM_BUILD_COMMIT)
  set(DEMOGYM_BUILD_COMMIT "unknown")
endif()
configure_file(benchmark/builtin_suites.cc.in ${CMAKE_CURRENT_BINARY_DIR}/benchmark/builtin_suites.cc
  @ONLY)

# The experiments (docs/design.md §8): one record per experiment, one
# registration line each (register_experiments.cc), and the three pipelines
# (imitation, identification, dagger) they run against a server through the client
# library.
add_library(demogym_experiments STATIC
  experiment.cc
  registry.cc
  register_experiments.cc
  results_file.cc
  imitation.cc
  identification.cc
  seed_sweep.cc
  cartpole.cc
  furuta_bc.cc
  muscle_bc.cc
  sysid_furuta_nnarmax.cc
  sysid_muscle.cc
  sysid_flexarm.cc
  dagger.cc
  cartpole_dagger.cc
  furuta_dagger.cc
  flexarm_imitation.cc
  benchmark/suite.cc
  benchmark/cell.cc
  benchmark/benchmark.cc
  benchmark/benchmark_markdown.cc
  benchmark/robustness_summary.cc
  benchmark/summary_files.cc
  benchmark/archive.cc
  ${CMAKE_CURRENT_BINARY_DIR}/benchmark/builtin_suites.cc)
demogym_target_defaults(demogym_experiments)
target_link_libraries(demogym_experiments PUBLIC demogym_jobs
  PRIVATE demogym_learners demogym_policy_controller demogym_sysid demogym_envs)
