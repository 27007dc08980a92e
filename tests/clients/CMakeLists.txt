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

# Asynchronous vector steps (docs/design.md §2.5.1): in-process servers and
# demogym-server processes (stopped and killed) on tcp://127.0.0.1:*.
add_executable(async_step_test async_step_test.cc)
demogym_target_defaults(async_step_test)
target_link_libraries(async_step_test PRIVATE demogym_client demogym_server GTest::gtest_main)
add_dependencies(async_step_test demogym-server)
target_compile_definitions(async_step_test PRIVATE
  DEMOGYM_SERVER_PATH="$<TARGET_FILE:demogym-server>")
gtest_discover_tests(async_step_test)

# The asynchronous hot path's allocations, counted by a malloc of its own
# (a binary of its own so that no other test runs with it; not under the
# sanitizers, whose malloc it would replace).
if(NOT DEMOGYM_SANITIZE)
  add_executable(async_alloc_test async_alloc_test.cc)
  demogym_target_defaults(async_alloc_test)
  target_link_libraries(async_alloc_test PRIVATE demogym_client demogym_server GTest::gtest_main)
  gtest_discover_tests(async_alloc_test)
endif()
