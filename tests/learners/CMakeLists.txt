add_executable(learners_test
  dataset_test.cc
  dataset_damage_test.cc
  levenberg_marquardt_test.cc
  mlp_test.cc
  policy_file_test.cc
  features_test.cc
  behavioural_cloning_test.cc
  linear_start_test.cc)
demogym_target_defaults(learners_test)
# the damage tests edit files with the HDF5 C API
target_link_libraries(learners_test PRIVATE demogym_learners demogym_policy_conversion
  demogym_policy_controller GTest::gtest_main
  ${HDF5_C_LIBRARIES})
gtest_discover_tests(learners_test)
add_subdirectory(sysid)
