# The server's tests, one file per piece of server/ (server_test.cc: the
# front end's lifecycle, loop and decoding) plus wire, batch and main.
add_executable(server_test
  server_fixture.cc
  server_test.cc
  requests_test.cc
  handle_table_test.cc
  reply_cache_test.cc
  curve_auth_test.cc
  connections_test.cc
  ownership_test.cc
  message_conversion_test.cc
  step_reply_writer_test.cc
  batch_test.cc
  episode_writer_test.cc
  main_test.cc
  fairness_test.cc
  front_end_step_test.cc
  protobuf_log_test.cc)
demogym_target_defaults(server_test)
target_link_libraries(server_test PRIVATE demogym_server cppzmq GTest::gtest_main)
# main_test runs the built server binary as a real process
add_dependencies(server_test demogym-server)
target_compile_definitions(server_test PRIVATE
  DEMOGYM_SERVER_PATH="$<TARGET_FILE:demogym-server>")
gtest_discover_tests(server_test)

# Demonstrate with a pupil in the loop (DAgger): batch functions, datasets and
# the C++ client against a real server on tcp://127.0.0.1:*.
add_executable(demonstrate_pupil_test demonstrate_pupil_test.cc)
demogym_target_defaults(demonstrate_pupil_test)
target_link_libraries(demonstrate_pupil_test PRIVATE
  demogym_jobs demogym_server demogym_learners GTest::gtest_main)
gtest_discover_tests(demonstrate_pupil_test)

# The whole server's budgets (docs/design.md §11): the server in process
# (direct and on tcp://127.0.0.1:*) and the C++ client sizing its requests.
add_executable(budgets_test server_fixture.cc budgets_test.cc)
demogym_target_defaults(budgets_test)
target_link_libraries(budgets_test PRIVATE
  demogym_jobs demogym_server demogym_learners cppzmq GTest::gtest_main)
gtest_discover_tests(budgets_test)

# Bounded memory for unread replies and queued requests (docs/design.md
# §11.9): slow readers and request floods against the server binary.
add_executable(flow_test flow_test.cc)
demogym_target_defaults(flow_test)
target_link_libraries(flow_test PRIVATE demogym_proto cppzmq GTest::gtest_main)
add_dependencies(flow_test demogym-server)
target_compile_definitions(flow_test PRIVATE
  DEMOGYM_SERVER_PATH="$<TARGET_FILE:demogym-server>")
gtest_discover_tests(flow_test PROPERTIES TIMEOUT 300)
