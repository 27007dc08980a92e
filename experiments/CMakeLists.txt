# The experiments (docs/design.md §8): one record per experiment, one
# registration line each (register_experiments.cc), and the three pipelines
# (imitation, identification, dagger) they run against a server through the client
# library.
add_library(demogym_experiments STATIC
  experiment.cc
  registry.cc
  register_experiments.cc
  results_file.cc
  imitation.cc
  identification.cc
  seed_sweep.cc
  cartpole.cc
  furuta_bc.cc
  muscle_bc.cc
  sysid_furuta_nnarmax.cc
  sysid_muscle.cc
  sysid_flexarm.cc
  dagger.cc
  cartpole_dagger.cc
  furuta_dagger.cc)
demogym_target_defaults(demogym_experiments)
target_link_libraries(demogym_experiments PUBLIC demogym_jobs
  PRIVATE demogym_learners demogym_sysid)
