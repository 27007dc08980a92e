# C++ client tests against a real server on tcp://127.0.0.1:*.
add_executable(client_test client_test.cc demonstrations_test.cc endpoints_test.cc journal_test.cc
  retry_test.cc security_test.cc step_reply_reader_test.cc field_layout_test.cc)
demogym_target_defaults(client_test)
target_link_libraries(client_test PRIVATE
  demogym_jobs demogym_server demogym_learners GTest::gtest_main)
gtest_discover_tests(client_test)

# FurutaSwingUp-v0 and furuta-energy-lqr through a real server
add_executable(furuta_remote_test furuta_remote_test.cc)
demogym_target_defaults(furuta_remote_test)
target_link_libraries(furuta_remote_test PRIVATE
  demogym_jobs demogym_server demogym_learners GTest::gtest_main)
gtest_discover_tests(furuta_remote_test)
