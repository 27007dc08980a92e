add_executable(envs_test
  env_contract_test.cc
  cartpole_test.cc
  furuta_test.cc
  flexarm_reference_test.cc
  flexarm_test.cc
  muscle_arm_test.cc
  common/noise_test.cc)
demogym_target_defaults(envs_test)
target_link_libraries(envs_test PRIVATE demogym_envs GTest::gtest_main)
gtest_discover_tests(envs_test)
