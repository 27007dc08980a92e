add_executable(sysid_test
  regressors_test.cc
  units_test.cc
  elman_test.cc
  model_test.cc
  validation_test.cc
  model_file_test.cc
  records_test.cc)
demogym_target_defaults(sysid_test)
target_link_libraries(sysid_test PRIVATE demogym_sysid GTest::gtest_main)
gtest_discover_tests(sysid_test)
