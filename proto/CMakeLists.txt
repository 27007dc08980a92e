add_library(demogym_proto STATIC demogym.proto)
protobuf_generate(
  TARGET demogym_proto
  LANGUAGE cpp
  IMPORT_DIRS ${PROJECT_SOURCE_DIR}
  PROTOC_OUT_DIR ${PROJECT_BINARY_DIR}/proto)
target_include_directories(demogym_proto SYSTEM PUBLIC $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}>
                                                    $<INSTALL_INTERFACE:include/demogym>)
target_link_libraries(demogym_proto PUBLIC protobuf::libprotobuf)

# Wire <-> C++ conversions a client needs (docs/design.md §1.1): options,
# specs, infos, trajectories, error codes. Core alone below it (the env types
# it converts are plain structs of envs/common/env.h), so a client links no
# Bullet, HDF5, env or teacher.
add_library(demogym_wire STATIC message_conversion.cc)
demogym_target_defaults(demogym_wire)
target_link_libraries(demogym_wire PUBLIC demogym_proto demogym_core)

# Policies on the wire (Mlp message <-> the learners' Policy): the server and
# the demonstration/evaluation jobs.
add_library(demogym_policy_conversion STATIC policy_conversion.cc)
demogym_target_defaults(demogym_policy_conversion)
target_link_libraries(demogym_policy_conversion PUBLIC demogym_wire demogym_proto demogym_learners)
