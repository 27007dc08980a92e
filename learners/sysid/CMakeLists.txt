# Identification (docs/design.md §7; seeds 000, 002, 003): regressors, NNARX/NNARMAX/
# NNOE, LNU/QNU, Elman, validation and the model file.
add_library(demogym_sysid STATIC
  regressors.cc
  units.cc
  elman.cc
  model.cc
  validation.cc
  model_file.cc
  records.cc)
demogym_target_defaults(demogym_sysid)
target_link_libraries(demogym_sysid PUBLIC demogym_learners nlohmann_json::nlohmann_json Eigen3::Eigen
  PRIVATE demogym_core)
