add_library(demogym_learners STATIC
  dataset.cc
  dataset_merge.cc
  gymnasium_spec.cc
  levenberg_marquardt.cc
  mlp.cc
  json_file.cc
  policy_file.cc
  behavioural_cloning.cc
  features.cc
  mlp_ensemble.cc
  linear_start.cc)
demogym_target_defaults(demogym_learners)
target_include_directories(demogym_learners SYSTEM PUBLIC ${HDF5_C_INCLUDE_DIRS})
target_link_libraries(demogym_learners PUBLIC demogym_core nlohmann_json::nlohmann_json Eigen3::Eigen
  PRIVATE Threads::Threads ${HDF5_C_LIBRARIES})
add_subdirectory(sysid)

# A policy as an env's controller (PolicyController: the learners' Policy
# behind the teachers' Controller), a library of its own so that
# demogym_learners links no env or teacher (docs/design.md §1.2).
add_library(demogym_policy_controller STATIC policy_controller.cc)
demogym_target_defaults(demogym_policy_controller)
target_link_libraries(demogym_policy_controller PUBLIC demogym_learners demogym_teachers)
