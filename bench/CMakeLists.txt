# Benchmarks of docs/design.md §10, reported as ratios against a baseline measured in
# the same run (`demogym bench`).
find_package(nlohmann_json 3 REQUIRED)

add_library(demogym_bench STATIC
  bench.cc
  step_latency.cc
  batch_throughput.cc
  in_process_envs.cc
  async_steps.cc
  demonstration_speed.cc
  training.cc
  load.cc
  noisy_neighbour.cc
  scale_throughput.cc
  merge_speed.cc
  client_step.cc
  flexarm_speed.cc)
demogym_target_defaults(demogym_bench)
target_link_libraries(demogym_bench PUBLIC demogym_jobs nlohmann_json::nlohmann_json
  PRIVATE demogym_server demogym_envs demogym_teachers demogym_learners Threads::Threads)
target_compile_definitions(demogym_bench PRIVATE DEMOGYM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
