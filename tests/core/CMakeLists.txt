add_executable(core_test options_test.cc statistics_test.cc endpoint_test.cc)
demogym_target_defaults(core_test)
target_link_libraries(core_test PRIVATE demogym_core GTest::gtest_main)
gtest_discover_tests(core_test)
