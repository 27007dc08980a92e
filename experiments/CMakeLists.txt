# The seed experiments (docs/design.md §8): imitation and identification
# pipelines run against a server through the client library.
add_library(demogym_experiments STATIC experiments.cc sysid_experiments.cc)
demogym_target_defaults(demogym_experiments)
target_link_libraries(demogym_experiments PUBLIC demogym_client
  PRIVATE demogym_learners demogym_sysid)
