# A program outside the demogym tree that uses the jobs, built against an
# installed demogym (tests/packaging/package_check.py): find_package with
# COMPONENTS jobs + demogym::jobs. (The client alone is README's program.)
cmake_minimum_required(VERSION 3.22)
project(demogym_jobs_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(demogym 0.1 CONFIG REQUIRED COMPONENTS jobs)
add_executable(jobs_consumer main.cc)
target_compile_options(jobs_consumer PRIVATE -Wall -Wextra)
target_link_libraries(jobs_consumer PRIVATE demogym::jobs)
