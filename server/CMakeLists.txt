# The environment server (SPEC §2, §11): library + `demogym-server`.
add_library(demogym_server STATIC
  server.cc
  worker.cc
  batch.cc)
demogym_target_defaults(demogym_server)
target_link_libraries(demogym_server PUBLIC
  demogym_wire demogym_envs demogym_teachers demogym_learners cppzmq Threads::Threads)

add_executable(demogym-server main.cc)
demogym_target_defaults(demogym-server)
target_link_libraries(demogym-server PRIVATE demogym_server)
