// FlexArm-v0: the planar double-link flexible manipulator of seed 002 (Jamali
// et al., JVE 20(2), 2018: two motor-driven hubs, link 1 2 mm and link 2 1 mm
// thick, joint 2 moving within +-90 deg, an accelerometer at each link end,
// bang-bang excitation, 9 s records sampled at 0.01 s). The seed gives no
// dimensions; the parameters are docs/design.md §4.4's (options, defaults):
// aluminium links L1 = L2 = 0.5 m, 40 mm wide set vertical (rhoA = 0.216 /
// 0.108 kg/m, EI = 1.84 / 0.23 N m^2), hub 1 J_h1 = 1.2e-4 kg m^2, motor-2
// assembly m_h2 = 0.40 kg, J_h2 = 2e-4 kg m^2 on the link-1 tip, hub-2 rotor
// J_r2 = 5.4e-5 kg m^2, 0.01 kg accelerometers, viscous hub friction
// b = 5e-3 / 1e-3 N m s/rad (Coulomb 0), stiffness-proportional structural
// damping c = beta k with beta = 2 zeta / omega_d (zeta = 0.02 at 11.25 Hz),
// a joint-2 stop at +-90 deg (penalty 20 N m/rad, 0.2 N m s/rad), and
// current-mode drives tau_i = Kt_i u_i with Kt = 0.15 / 0.026 N m/V.
//
// Model: each link a chain of rigid segments joined by rotational springs
// k = EI / l (option `segments` = N, 2..16, default 6: 2N + 2 joints), in a
// horizontal plane (no gravity torque); the chain and its kinematics are in
// flexarm_kinematics.h, the equation of motion
//   M(q) qdd + C(q, qd) qd + K q + D qd = B tau - F_fric - tau_stop
// and its Eigen reference in flexarm_reference.h.
// Bullet: fixed-base btMultiBody of 2N + 2 revolute-z links, no colliders,
// gravity 0, link damping 0, no velocity clamp, never asleep
// (envs/common/bullet_world.h). Integrator (option integrator): verlet
// (default) -> velocity Verlet with a predicted velocity on Bullet's forward
// dynamics (envs/common/multibody_stepper.h): two articulated-body solves per
// internal step, the spring, damper, friction, stop and motor torques
// re-evaluated at each; second order, no energy drift undamped (4e-4 over
// 20 s at 20 mrad, 0.4 ms). semi_implicit_euler -> Bullet's own step (one
// solve, first order: the Coriolis torques at the old rates drift the
// undamped energy by 5 % over 20 s at 20 mrad). Explicit springs need
// omega_max h <= 1 (Verlet) or <= 0.5 (semi-implicit Euler): physics_dt =
// 0.4 ms by default (25 substeps; omega_max = 2465 rad/s for N = 6, so
// omega_max h = 0.99; semi_implicit_euler needs physics_dt = 0.2 ms); Make()
// refuses a step the stiffest mode cannot take (N = 8 needs 0.2 ms). Reasons
// and measurements: docs/decisions.md "FlexArm integrator".
//
// Task (option task): excite (default) or reach, a point-to-point move of
// both hubs (docs/design.md §4.4, docs/decisions.md "FlexArm reach").
//
// State:       [q; qd] with q = [theta1, phi_1..N, theta2, psi_1..N] (rad,
//              relative angles; theta2 from the last link-1 segment), 4N + 4 values;
//              reach appends the targets [theta1*, theta2*] (rad, constant
//              during the episode): 4N + 6 values.
// Action:      [u1, u2] drive voltages in [-5, 5] V (clipped).
// Observation: [theta1, theta1_dot, theta2, theta2_dot, a1, a2]: hub angles
//              quantised to the encoder (encoder_cpr = 2000 counts/turn, the
//              HEDL-5540 in quadrature; 0 = exact), hub rates, and the tip
//              accelerations normal to the tip segments
//              a_k = n_tip . (J qdd + Jdot qd) [m/s^2] (qdd of the last
//              internal step's last solve), with Gaussian noise accel_noise_std = 0.02
//              m/s^2 drawn from the episode's task stream; accel_units = volt
//              reports 100 mV/g instead. observe_deflection appends the tip
//              deflections [w1, w2] [m] from the line of each hub.
//              observe_estimate appends a steady-state Kalman filter's
//              estimate of [q; qd] (4N + 4 values, names NAME_est; the
//              filter of flex-lqg at theta2 = 0, envs/flexarm_observer.h);
//              task reach gives the hub angles relative to the targets
//              (theta1_error_est, theta2_error_est: the goal's error),
//              run in the env on the noisy theta1, theta2, a1, a2 and the
//              voltages applied (disturbance included); Reset starts it at
//              rest, straight, at the encoder angles. reach appends
//              [theta1*, theta2*] last: the command, never noisy.
// Start:       excite: fixed: at rest, straight links, hubs at 0. Random: at
//              rest, straight, theta1 ~ U(-pi, pi), theta2 ~ U(-20, 20) deg.
//              grid36: theta1 = k * 10 deg, k = 0..35, the rest 0 (theta1 is
//              a symmetry of the horizontal arm; the grid follows
//              docs/design.md §8's convention).
//              reach: always from rest, straight, hubs at 0. Fixed targets
//              (20, 40) deg; random: theta1* ~ U(-R1, R1), theta2* ~ U(-R2,
//              R2) with R1 = target1_range_deg = 25, R2 = target2_range_deg
//              = 50 (below the stop); grid36: the 6 x 6 targets
//              {-5, -3, -1, 1, 3, 5} / 5 x R1 by the same x R2
//              ({-25, -15, -5, 5, 15, 25} x {-50, -30, -10, 10, 30, 50} deg).
// Reward:      -(stop penetration) [rad]: 0 unless joint 2 is past the stop;
//              reach adds -((theta1 - theta1*)^2 + (theta2 - theta2*)^2) [rad^2].
// Termination: never.
// Truncation:  after max_episode_steps = 900 (9 s, the seed's record);
//              reach: 600 (6 s).
// Success:     task `excite`: the arm was excited (a hub rate reached
//              0.05 rad/s at some control step) and the joint-2 stop was
//              never hit (|theta2| > stop angle at no internal step). The
//              env layer has no per-episode outcome fields, so "stop hit"
//              is reported as failure; "not excited" keeps doing nothing
//              from counting as an excitation experiment.
//              task `reach`: the stop never hit and, over the final 1 s
//              (100 steps) of the true state, for each hub i with
//              e_i = theta_i - theta_i*: |mean e_i| <= 1 deg, std e_i <=
//              0.5 deg (population), RMS(theta_i_dot) <= 2 deg/s, and the
//              RMS of the true (noise-free) tip acceleration a_i at the
//              control steps <= 0.2 m/s^2 (the env keeps them beside the
//              window: FinalTipAccelerationRms). Doing nothing fails: no
//              grid target is within 1 deg of the start.
#ifndef DEMOGYM_ENVS_FLEXARM_H_
#define DEMOGYM_ENVS_FLEXARM_H_

#include <memory>
#include <vector>

#include "envs/common/bullet_world.h"
#include "envs/common/env.h"
#include "envs/common/multibody_stepper.h"
#include "envs/flexarm_kinematics.h"
#include "envs/flexarm_observer.h"
#include "envs/flexarm_reference.h"

namespace demogym {

class FlexArmEnv : public Env {
 public:
  explicit FlexArmEnv(const Options& options);

  const FlexArmParams& params() const { return model_->params(); }
  const FlexArmModel& model() const { return *model_; }
  Eigen::Vector2d torque_constants() const { return torque_constants_; }
  // The encoder step [rad] (0 = exact angles), the accelerometer noise std
  // [m/s^2] and the factor from m/s^2 to the reported unit.
  double encoder_step() const { return encoder_step_; }
  double accel_noise_std() const { return accel_noise_std_; }
  double accel_scale() const { return accel_scale_; }
  bool observe_deflection() const { return observe_deflection_; }
  // True when the observation carries the built-in filter's state estimate.
  bool observe_estimate() const { return observer_ != nullptr; }
  // True once joint 2 went past the stop in this episode.
  bool stop_hit() const { return stop_hit_; }
  // True for task reach (option task).
  bool reach() const { return reach_; }
  // Task reach: the target ranges [rad] of theta1*, theta2*.
  Eigen::Vector2d target_range() const { return target_range_; }
  // RMS of the true (noise-free) tip accelerations [a1, a2] over the last
  // min(steps, success_window_steps()) control steps of the episode [m/s^2].
  Eigen::Vector2d FinalTipAccelerationRms(int steps) const;
  // At rest, straight links, hub angles 0 (reach: targets 20 deg, 40 deg).
  Eigen::VectorXd FixedInitialState() const override;
  // excite: theta1 = k * 10 deg, k = 0..35, other states 0; reach: see the file comment.
  std::vector<Eigen::VectorXd> ExecutionGrid() const override;

 protected:
  void SetPlantState(const Eigen::Ref<const Eigen::VectorXd>& state) override;
  void AdvancePlant(const Eigen::Ref<const Eigen::VectorXd>& action) override;
  void ReadPlantState(Eigen::Ref<Eigen::VectorXd> state) const override;
  void Observe(const Eigen::Ref<const Eigen::VectorXd>& state,
               Eigen::Ref<Eigen::VectorXd> obs) const override;
  void PostprocessObservation(Eigen::Ref<Eigen::VectorXd> obs) const override;
  void FinishObservation(Eigen::Ref<Eigen::VectorXd> obs) override;
  double Reward(const Eigen::Ref<const Eigen::VectorXd>& state,
                const Eigen::Ref<const Eigen::VectorXd>& action) const override;
  bool IsSuccess(const Eigen::Ref<const Eigen::MatrixXd>& window) const override;
  Eigen::VectorXd SampleInitialState(Rng* rng) const override;
  void OnEpisodeStart(Rng* task_rng) override;

 private:
  bool IsReachSuccess(const Eigen::Ref<const Eigen::MatrixXd>& window) const;

  std::unique_ptr<FlexArmModel> model_;
  Eigen::Vector2d torque_constants_;
  double encoder_step_ = 0;  // [rad], 0 = no quantisation
  double accel_noise_std_ = 0.02;
  double accel_scale_ = 1.0;  // m/s^2 -> reported unit
  bool observe_deflection_ = false;
  bool stop_hit_ = false;
  bool reach_ = false;
  Eigen::Vector2d target_range_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d targets_ = Eigen::Vector2d::Zero();  // [theta1*, theta2*] (reach)
  // ring buffer of the true tip accelerations of the last control steps (2 x window)
  Eigen::Matrix2Xd tip_accelerations_;
  int tip_next_ = 0, tip_count_ = 0;
  std::unique_ptr<BulletWorld> world_;
  std::unique_ptr<MultibodyStepper> stepper_;
  int n_ = 0;
  Eigen::VectorXd q_, qd_, qdd_;
  mutable Rng accel_rng_;
  // observe_estimate: the filter, whether it has its first measurement, and
  // the voltages the plant received in the last step
  std::unique_ptr<FlexArmObserver> observer_;
  bool observer_started_ = false;
  Eigen::Vector2d applied_action_ = Eigen::Vector2d::Zero();
};

// The Bullet multibody of `model`'s chain: one revolute-z link per body,
// gravity 0 (the env's plant; the tests step it by hand).
std::unique_ptr<BulletWorld> MakeFlexArmWorld(const FlexArmModel& model);

std::unique_ptr<Env> MakeFlexArm(const Options& options);

}  // namespace demogym

#endif  // DEMOGYM_ENVS_FLEXARM_H_
