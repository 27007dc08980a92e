# C++ client and CLI tests against a real server on tcp://127.0.0.1:*.
find_package(nlohmann_json 3 REQUIRED)

add_executable(client_test client_test.cc cli_test.cc cli_collect_test.cc cli_sysid_test.cc
  cli_sysid_experiment_test.cc demonstrations_test.cc retry_test.cc security_test.cc)
demogym_target_defaults(client_test)
target_link_libraries(client_test PRIVATE
  demogym_client demogym_server demogym_learners nlohmann_json::nlohmann_json GTest::gtest_main)
# the CLI test runs the built binary as a real process
add_dependencies(client_test demogym)
target_compile_definitions(client_test PRIVATE
  DEMOGYM_CLI_PATH="$<TARGET_FILE:demogym>")
gtest_discover_tests(client_test)

# FurutaSwingUp-v0 and furuta-energy-lqr through a real server
add_executable(furuta_remote_test furuta_remote_test.cc)
demogym_target_defaults(furuta_remote_test)
target_link_libraries(furuta_remote_test PRIVATE
  demogym_client demogym_server demogym_learners GTest::gtest_main)
gtest_discover_tests(furuta_remote_test)
