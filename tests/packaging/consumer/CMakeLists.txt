# A program outside the demogym tree, built against an installed demogym
# (tests/packaging/package_check.py): find_package + demogym::client.
cmake_minimum_required(VERSION 3.22)
project(demogym_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(demogym 0.1 CONFIG REQUIRED)
add_executable(consumer main.cc)
target_compile_options(consumer PRIVATE -Wall -Wextra)
target_link_libraries(consumer PRIVATE demogym::client)
