# The `demogym` command line (docs/design.md §9): one cmd_*.cc per command.
add_executable(demogym
  main.cc
  args.cc
  json_format.cc
  cmd_envs.cc
  cmd_rollout.cc
  cmd_bench.cc
  cmd_collect.cc
  cmd_evaluate.cc
  cmd_train.cc
  cmd_dagger.cc
  cmd_experiment.cc
  cmd_sysid.cc
  cmd_keygen.cc
  cmd_merge.cc
  outputs.cc
  cmd_benchmark.cc
  benchmark_page.cc)
demogym_target_defaults(demogym)
target_link_libraries(demogym PRIVATE
  demogym_jobs demogym_experiments demogym_server demogym_bench demogym_learners
  demogym_sysid nlohmann_json::nlohmann_json)
# --version: the project version of CMakeLists.txt's project()
target_compile_definitions(demogym PRIVATE DEMOGYM_VERSION="${PROJECT_VERSION}")
# the source tree whose clients/python draws the benchmark page (cli/benchmark_page.h)
set_source_files_properties(benchmark_page.cc PROPERTIES
  COMPILE_DEFINITIONS DEMOGYM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
