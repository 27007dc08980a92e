# The C++ package (cmake/install.cmake): install into a temporary prefix, build
# a consumer with find_package and with pkg-config, run it, build the .deb.
# Not in the sanitizer build: its libraries need -fsanitize in every consumer.
if(NOT DEMOGYM_SANITIZE)
  add_test(NAME packaging
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/package_check.py
            ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(packaging PROPERTIES TIMEOUT 240)
endif()

# The Python client installed beside it: the README's install path in a fresh
# venv, the Quickstart run from outside the repository with only PATH and HOME.
if(NOT DEMOGYM_SANITIZE)
  add_test(NAME packaging_python
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python_install_check.py
            ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(packaging_python PROPERTIES TIMEOUT 420)
endif()
