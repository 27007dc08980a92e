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

# A measurement tool, not a test (docs/decisions.md "FlexArm reach: vibration in
# the settled phase"): build with `--target flex_tip_floor`.
add_executable(flex_tip_floor EXCLUDE_FROM_ALL flex_tip_floor.cc)
demogym_target_defaults(flex_tip_floor)
target_link_libraries(flex_tip_floor PRIVATE demogym_teachers)
