add_library(demogym_proto STATIC demogym.proto)
protobuf_generate(
  TARGET demogym_proto
  LANGUAGE cpp
  IMPORT_DIRS ${PROJECT_SOURCE_DIR}
  PROTOC_OUT_DIR ${PROJECT_BINARY_DIR}/proto)
target_include_directories(demogym_proto SYSTEM PUBLIC $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}>
                                                    $<INSTALL_INTERFACE:include/demogym>)
target_link_libraries(demogym_proto PUBLIC protobuf::libprotobuf)

# Wire <-> C++ conversions shared by the server and the clients: specs,
# steps and trajectories, policies (and a policy as an env's controller),
# CURVE key files.
add_library(demogym_wire STATIC wire.cc policy_wire.cc curve_keys.cc)
demogym_target_defaults(demogym_wire)
target_link_libraries(demogym_wire PUBLIC demogym_proto demogym_envs demogym_teachers
  demogym_learners PRIVATE cppzmq)
