add_executable(learners_test
  dataset_test.cc
  levenberg_marquardt_test.cc
  mlp_test.cc
  policy_file_test.cc
  behavioural_cloning_test.cc)
demogym_target_defaults(learners_test)
target_link_libraries(learners_test PRIVATE demogym_learners demogym_policy_wire GTest::gtest_main)
gtest_discover_tests(learners_test)
add_subdirectory(sysid)
