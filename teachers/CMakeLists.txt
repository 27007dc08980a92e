add_library(demogym_teachers STATIC
  common/lqr.cc
  common/teacher.cc
  common/rollout.cc
  common/parallel_episodes.cc
  common/mixing.cc
  bangbang_pd.cc
  energy_lqr.cc
  furuta_energy_lqr.cc
  muscle_pid.cc
  muscle_mlprs.cc
  bangbang_excite.cc
  flex_lqg.cc
  uniform_random.cc
  register_teachers.cc)
demogym_target_defaults(demogym_teachers)
target_link_libraries(demogym_teachers PUBLIC demogym_envs PRIVATE Threads::Threads)
