cmake_minimum_required(VERSION 3.22)
project(demogym VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
# the static libraries also go into libdemogym_embedded.so (server/embedded.h)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(DEMOGYM_BUILD_TESTS "Build the test suite" ON)
# A separate build dir each (scripts/sanitize.sh): build-asan, build-fuzz.
option(DEMOGYM_SANITIZE "Build with AddressSanitizer + UBSan, halting on the first error" OFF)
option(DEMOGYM_FUZZ "Build the libFuzzer target tests/fuzz (needs clang)" OFF)

if(DEMOGYM_SANITIZE OR DEMOGYM_FUZZ)
  set(demogym_sanitizers -fsanitize=address,undefined -fno-omit-frame-pointer
                         -fno-sanitize-recover=all)
  add_compile_options(${demogym_sanitizers})
  add_link_options(-fsanitize=address,undefined)
endif()
if(DEMOGYM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "DEMOGYM_FUZZ needs clang (libFuzzer): configure with "
                        "CC=clang CXX=clang++ cmake -S . -B build-fuzz -DDEMOGYM_FUZZ=ON")
  endif()
  # coverage instrumentation everywhere; the fuzz target links libFuzzer
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# Debian's packages: libbullet-dev (float64 build), libeigen3-dev,
# libprotobuf-dev + protobuf-compiler, libzmq3-dev + cppzmq-dev,
# libgtest-dev, libbenchmark-dev.
find_package(PkgConfig REQUIRED)
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet-float64)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Protobuf REQUIRED)
find_package(cppzmq REQUIRED)
find_package(Threads REQUIRED)
find_package(benchmark REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(nlohmann_json 3 REQUIRED)

# Our own code builds with warnings on and must build without any.
function(demogym_target_defaults target)
  target_compile_options(${target} PRIVATE -Wall -Wextra)
  # installed headers keep their paths under include/demogym (cmake/install.cmake)
  target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                              $<INSTALL_INTERFACE:include/demogym>)
endfunction()

# The floors, lowest first (docs/design.md §1); a floor includes only those
# below it.
add_subdirectory(core)
add_subdirectory(envs)
add_subdirectory(teachers)
add_subdirectory(learners)
add_subdirectory(proto)
add_subdirectory(server)
add_subdirectory(clients/cpp)
add_subdirectory(experiments)
add_subdirectory(bench)
add_subdirectory(cli)

# An include that runs up a floor fails the build (scripts/check_layers.py).
add_custom_target(demogym_layering ALL
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/check_layers.py
  COMMENT "Checking the floors (docs/design.md §1)"
  VERBATIM)

# cmake --install, find_package(demogym), demogym.pc, cpack -G DEB
include(cmake/install.cmake)

if(DEMOGYM_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DEMOGYM_FUZZ)
  enable_testing()
  add_subdirectory(tests/fuzz)
endif()
