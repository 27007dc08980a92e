# The `demogym` CLI run as a real process against a real server.
add_executable(cli_test cli_test.cc cli_collect_test.cc cli_sysid_test.cc
  cli_experiment_test.cc cli_sysid_experiment_test.cc cli_seeds_test.cc cli_dagger_test.cc
  cli_option_error_test.cc cli_merge_test.cc cli_outputs_test.cc cli_help_test.cc
  cli_errors_test.cc cli_policy_convention_test.cc)
demogym_target_defaults(cli_test)
target_link_libraries(cli_test PRIVATE
  demogym_jobs demogym_server demogym_learners demogym_experiments
  nlohmann_json::nlohmann_json GTest::gtest_main)
add_dependencies(cli_test demogym demogym-server)
target_compile_definitions(cli_test PRIVATE DEMOGYM_CLI_PATH="$<TARGET_FILE:demogym>"
  DEMOGYM_SERVER_PATH="$<TARGET_FILE:demogym-server>" DEMOGYM_PROJECT_VERSION="${PROJECT_VERSION}")
gtest_discover_tests(cli_test)

# `demogym benchmark` (run, archive, unpack, compare) and `merge --benchmark`
# (a one-cell suite file).
add_executable(cli_benchmark_test cli_benchmark_test.cc cli_benchmark_compare_test.cc)
demogym_target_defaults(cli_benchmark_test)
target_link_libraries(cli_benchmark_test PRIVATE GTest::gtest_main)
add_dependencies(cli_benchmark_test demogym)
target_compile_definitions(cli_benchmark_test PRIVATE DEMOGYM_CLI_PATH="$<TARGET_FILE:demogym>")
gtest_discover_tests(cli_benchmark_test)
