add_library(demogym_envs STATIC
  common/noise.cc
  common/bullet_world.cc
  common/multibody_stepper.cc
  common/env.cc
  common/registry.cc
  cartpole_reference.cc
  cartpole.cc
  furuta_reference.cc
  furuta.cc
  flexarm_kinematics.cc
  flexarm_reference.cc
  flexarm_observer.cc
  flexarm.cc
  muscle_pneumatics.cc
  muscle_arm.cc
  register_envs.cc)
demogym_target_defaults(demogym_envs)
target_link_libraries(demogym_envs PUBLIC demogym_core Eigen3::Eigen PkgConfig::BULLET)
