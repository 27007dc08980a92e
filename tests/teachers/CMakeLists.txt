add_executable(teachers_test
  common/lqr_test.cc
  common/parallel_episodes_test.cc
  common/mixing_test.cc
  teacher_contract_test.cc
  bangbang_pd_test.cc
  energy_lqr_test.cc
  furuta_energy_lqr_test.cc
  muscle_pid_test.cc
  muscle_mlprs_test.cc
  bangbang_excite_test.cc
  flex_lqg_test.cc)
demogym_target_defaults(teachers_test)
target_link_libraries(teachers_test PRIVATE demogym_teachers GTest::gtest_main)
gtest_discover_tests(teachers_test)
