add_executable(core_test options_test.cc statistics_test.cc endpoint_test.cc)
demogym_target_defaults(core_test)
target_link_libraries(core_test PRIVATE demogym_core nlohmann_json::nlohmann_json GTest::gtest_main)
# written by scripts/statistics_golden.py from the Python twin
target_compile_definitions(core_test PRIVATE
  DEMOGYM_STATISTICS_GOLDEN="${CMAKE_CURRENT_SOURCE_DIR}/statistics_golden.json")
gtest_discover_tests(core_test)
