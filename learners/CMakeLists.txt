add_library(demogym_learners STATIC
  dataset.cc)
demogym_target_defaults(demogym_learners)
target_include_directories(demogym_learners SYSTEM PUBLIC ${HDF5_C_INCLUDE_DIRS})
target_link_libraries(demogym_learners PUBLIC demogym_teachers nlohmann_json::nlohmann_json ${HDF5_C_LIBRARIES})
