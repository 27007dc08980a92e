include(GoogleTest)
add_subdirectory(core)
add_subdirectory(envs)
add_subdirectory(teachers)
add_subdirectory(learners)
add_subdirectory(server)
add_subdirectory(clients)
add_subdirectory(cli)
add_subdirectory(experiments)
add_subdirectory(packaging)

# Python checks (Debian's /usr/bin/python3 with python3-pytest, -h5py, -numpy)
add_test(NAME pytest
  COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider --import-mode=importlib
          ${PROJECT_SOURCE_DIR}/tests)
set_tests_properties(pytest PROPERTIES
  ENVIRONMENT "DEMOGYM_BIN_DIR=${PROJECT_BINARY_DIR}/bin"
  TIMEOUT 600)
