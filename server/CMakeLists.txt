# The environment server (docs/design.md §2, §11): library + `demogym-server`.
# server.h (the public API) needs only envs, teachers and the wire types; the
# rest is the server's own business.
add_library(demogym_server STATIC
  server.cc
  client_lifetime.cc
  requests.cc
  handle_table.cc
  reply_cache.cc
  replies.cc
  curve_auth.cc
  allow_list.cc
  connections.cc
  log.cc
  worker.cc
  step_reply_writer.cc
  batch.cc
  episode_writer.cc
  seeds.cc
  wire_scan.cc)
demogym_target_defaults(demogym_server)
target_link_libraries(demogym_server
  PUBLIC demogym_wire demogym_policy_conversion demogym_policy_controller demogym_curve_keys
    demogym_envs demogym_teachers
  PRIVATE cppzmq Threads::Threads)

add_executable(demogym-server main.cc)
demogym_target_defaults(demogym-server)
target_link_libraries(demogym-server PRIVATE demogym_server)
# --version: the project version of CMakeLists.txt's project()
target_compile_definitions(demogym-server PRIVATE DEMOGYM_VERSION="${PROJECT_VERSION}")

# The server inside another program (server/embedded.h): the Python package
# loads it into its own process (docs/design.md §2.1.1). Not in a sanitized
# build: a sanitizer's runtime must come first in the program, which Python is
# not (the Python package then runs the demogym-server process instead).
if(NOT DEMOGYM_SANITIZE AND NOT DEMOGYM_FUZZ)
  add_library(demogym_embedded SHARED embedded.cc)
  demogym_target_defaults(demogym_embedded)
  target_link_libraries(demogym_embedded PRIVATE demogym_server)
  set_target_properties(demogym_embedded PROPERTIES
    LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib
    # only the C interface is exported; the rest stays inside
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  target_link_options(demogym_embedded PRIVATE -Wl,--exclude-libs,ALL -Wl,--no-undefined)
endif()
