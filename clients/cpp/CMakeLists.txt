# C++ client library and the `demogym` CLI (SPEC §2, §9).
find_package(nlohmann_json 3 REQUIRED)

add_library(demogym_client STATIC client.cc demonstrations.cc experiments.cc)
demogym_target_defaults(demogym_client)
target_link_libraries(demogym_client PUBLIC demogym_wire demogym_learners cppzmq)

# the identification experiments of issue 8 (`demogym experiment sysid-...`)
add_library(demogym_sysid_experiments STATIC sysid_experiments.cc)
demogym_target_defaults(demogym_sysid_experiments)
target_link_libraries(demogym_sysid_experiments PUBLIC demogym_client demogym_sysid)

add_executable(demogym
  cli/main.cc
  cli/args.cc
  cli/json_format.cc
  cli/cmd_envs.cc
  cli/cmd_rollout.cc
  cli/cmd_bench.cc
  cli/cmd_collect.cc
  cli/cmd_train.cc
  cli/cmd_sysid.cc
  cli/cmd_sysid_experiment.cc
  cli/cmd_keygen.cc)
demogym_target_defaults(demogym)
target_link_libraries(demogym PRIVATE
  demogym_client demogym_sysid_experiments demogym_server demogym_bench demogym_learners
  demogym_sysid nlohmann_json::nlohmann_json)
