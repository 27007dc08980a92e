add_executable(server_test
  server_test.cc
  wire_test.cc
  batch_test.cc
  main_test.cc)
demogym_target_defaults(server_test)
target_link_libraries(server_test PRIVATE demogym_server GTest::gtest_main)
# main_test runs the built server binary as a real process
add_dependencies(server_test demogym-server)
target_compile_definitions(server_test PRIVATE
  DEMOGYM_SERVER_PATH="$<TARGET_FILE:demogym-server>")
gtest_discover_tests(server_test)
