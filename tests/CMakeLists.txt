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

# Every sh and python block of README.md, run in a copy of the checkout
# against this build (tests/readme/run_readme.py). Not in the sanitizer build
# (the blocks run build/bin's programs).
if(NOT DEMOGYM_SANITIZE)
  add_test(NAME readme
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/readme/run_readme.py
            ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(readme PROPERTIES TIMEOUT 3000)
endif()

# The benchmark's results page: a one-cell run's index.html opened in headless
# Chromium (no console error, every image decoded, a screenshot); skipped
# (exit 77) only without chromium (tests/report/page_check.py).
if(NOT DEMOGYM_SANITIZE)
  add_test(NAME benchmark_page
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/report/page_check.py
            ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(benchmark_page PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()
