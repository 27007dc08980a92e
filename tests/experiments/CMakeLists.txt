# The experiments library: the registry, results.json's writer and the
# imitation and DAgger pipelines and the seed sweep against an in-process server on
# tcp://127.0.0.1:*.
add_executable(experiments_test registry_test.cc results_file_test.cc imitation_test.cc
  dagger_test.cc seed_sweep_test.cc)
demogym_target_defaults(experiments_test)
target_link_libraries(experiments_test PRIVATE
  demogym_experiments demogym_server demogym_learners nlohmann_json::nlohmann_json
  GTest::gtest_main)
gtest_discover_tests(experiments_test)

# The benchmark: suite file, averaged ensemble, cells, reference rows, summary, shards.
add_executable(benchmark_test benchmark_test.cc benchmark_suite_test.cc)
demogym_target_defaults(benchmark_test)
target_link_libraries(benchmark_test PRIVATE
  demogym_experiments demogym_server demogym_learners nlohmann_json::nlohmann_json
  GTest::gtest_main)
gtest_discover_tests(benchmark_test)

# The benchmark's results archive, the comparison against baselines, and one
# shipped baseline cell rerun bit for bit.
add_executable(benchmark_archive_test benchmark_archive_test.cc)
demogym_target_defaults(benchmark_archive_test)
target_link_libraries(benchmark_archive_test PRIVATE
  demogym_experiments demogym_server demogym_learners nlohmann_json::nlohmann_json
  GTest::gtest_main)
gtest_discover_tests(benchmark_archive_test)
