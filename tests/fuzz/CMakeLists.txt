# libFuzzer target (DEMOGYM_FUZZ=ON, clang): request decoding and dispatch
# against an in-process Server in direct mode, raw frames and structured
# request sequences (fuzz_dispatch.cc). `ctest -R fuzz_dispatch` runs it for
# DEMOGYM_FUZZ_SECONDS over tests/fuzz/corpus (a copy, so the checked-in
# corpus stays as it is) and fails on any crash, sanitizer report or leak.
add_executable(fuzz_dispatch fuzz_dispatch.cc request_builder.cc tame.cc)
demogym_target_defaults(fuzz_dispatch)
target_link_libraries(fuzz_dispatch PRIVATE demogym_server)
target_link_options(fuzz_dispatch PRIVATE -fsanitize=fuzzer)

set(DEMOGYM_FUZZ_SECONDS 120 CACHE STRING "seconds of the ctest fuzz run")
add_test(NAME fuzz_dispatch
  COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=1:halt_on_error=1
          UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
          sh -c "rm -rf corpus-run && cp -r '${CMAKE_CURRENT_SOURCE_DIR}/corpus' corpus-run && \
exec '$<TARGET_FILE:fuzz_dispatch>' -max_total_time=${DEMOGYM_FUZZ_SECONDS} -timeout=25 \
-rss_limit_mb=2048 -max_len=4096 -print_final_stats=1 corpus-run"
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(fuzz_dispatch PROPERTIES TIMEOUT 600 LABELS fuzz)
