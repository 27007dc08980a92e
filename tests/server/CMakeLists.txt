add_executable(server_test
  server_test.cc
  wire_test.cc
  batch_test.cc)
demogym_target_defaults(server_test)
target_link_libraries(server_test PRIVATE demogym_server GTest::gtest_main)
gtest_discover_tests(server_test)
