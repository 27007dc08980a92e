// Antagonistic pneumatic-muscle arm reaching a target angle (docs/design.md §4.3,
// seed 003 sections 2.1.2, 2.2 and 3.5: two muscles in antagonistic
// connection on on/off solenoid valves, one input u in [-1, 1] through PWM).
//
// Plant: one revolute joint in a horizontal plane (no gravity torque), driven
// through a pulley of radius r = 0.02 m by two pneumatic artificial muscles
// (FESTO MAS-20-like: l0 = 0.25 m, r0 = 10 mm, braid angle alpha0 = 25 deg,
// end-effect k = 1.45, pre-contraction eps0 = 0.1 at theta = 0). Muscle 1
// contracts when theta grows:
//   eps1 = eps0 + r theta / l0,   eps2 = eps0 - r theta / l0,
//   F_i = max(0, pi r0^2 p_i [a (1 - k eps_i)^2 - b]),  a = 3/tan^2 alpha0,
//         b = 1/sin^2 alpha0, p_i gauge (Tondu-Lopez),
//   J thetaddot = r (F1 - F2) - b_v thetadot.
// Joint stops at |theta| = theta_max = (eps_max - eps0) l0 / r = 1.879 rad
// (107.7 deg), where a muscle reaches its maximum contraction
// a (1 - k eps_max)^2 = b (eps_max = 0.2503; its force is 0 there). The stops
// are perfectly plastic: theta is held at the stop and the outward velocity
// is removed.
// Chambers: volume from the braid geometry plus a dead volume V_dead =
// 10 cm^3 (fittings, tubing; our choice, the seed gives none), polytropic
// pressure ODE with n = 1.2, R = 287 J/(kg K), T = 293 K:
//   V(eps) = (pi r0^2 l0 / sin^2 alpha0) (1 - eps) [1 - (1 - eps)^2 cos^2 alpha0] + V_dead,
//   dp/dt = (n R T / V) (qm_in - qm_out) - n (p / V) dV/dt   (p absolute).
// Valves: four on/off solenoids (inlet and exhaust per muscle), ISO 6358
// flow with sonic conductance C = 1 dm^3/(s bar) and critical ratio
// b_c = 0.3 (choked and subsonic branches, plus the ISO 6358-3 laminar
// branch for pressure ratios above 0.999), supply 600 kPa gauge, exhaust to
// the atmosphere at 101.3 kPa. Equations and sources: muscle_pneumatics.h.
// PWM (seed 003 Fig. 10, docs/design.md §4.3): within each PWM period (pwm_period,
// default = dt), for u > 0 muscle 1's inlet and muscle 2's exhaust are open
// for |u| pwm_period from the period's start, for u < 0 muscle 2's inlet and
// muscle 1's exhaust; then all valves close (u = 0: all closed). The open
// time is exact: the internal step in which the valves close is split at
// the closing instant. A constant u != 0 therefore drives both pressures to
// the supply/atmosphere ends at a rate set by |u|: the arm's final angle
// does not follow u (seed 003 Fig. 13), only its speed does.
// Arm: J = 0.1 kg m^2 and b_v = 10 N m s/rad, calibrated as docs/design.md §4.3 asks
// (docs/decisions.md "Muscle arm"): a full-duty step from rest at
// 3 bar in both muscles reaches 30 deg after 0.43 s, monotonically, no
// sustained oscillation (measured in tests/envs/muscle_arm_test.cc).
//
// Bullet model: fixed-base btMultiBody with one revolute link about +z
// through its centre of mass (inertia J about the axis; gravity along -z has
// no moment). Each 1 ms internal step (physics_dt): the muscle torque
// r (F1 - F2) and the friction -b_v thetadot at the step's start are applied
// as the joint torque and Bullet advances the joint (semi-implicit Euler);
// the joint stops act; then the chambers advance over the same step by
// operator splitting: the valve flow term (n R T / V) qm by RK4 at the
// step's start volume, with the valves of that part of the PWM period, then
// the volume term exactly, p <- p (V_old / V_new)^n, to the volume of the new
// angle. The split keeps a closed chamber on p V^n = const exactly and, for
// n = 1, p V / (R T) equal to the tracked mass to rounding. The chamber
// masses are tracked beside the pressures (diagnostics, see chamber()).
//
// State:       [theta, thetadot, p1, p2, theta_ref] (rad, rad/s, bar gauge,
//              bar gauge, rad). theta_ref is the episode's target, constant
//              during the episode.
// Observation: the state, plus sensor noise if asked on theta, thetadot,
//              p1 and p2 (each in its own unit: sensor_noise_deg = X puts
//              X pi/180 rad, rad/s and bar on them). theta_ref is the command,
//              not a measurement: it is never noisy (the 5th entry of
//              sensor_noise_std is ignored).
// Action:      u in [-1, 1] (PWM duty with its sign); outside values are
//              clipped (info action_clipped); the actuator disturbance is
//              added to u and clipped again.
// Start state: theta = 0 at rest, both muscles at initial_pressure_bar = 3
//              bar gauge (half the supply, the usual pre-charge of an
//              antagonistic pair), theta_ref ~ U(-target_range_deg,
//              +target_range_deg) = U(-50 deg, 50 deg). Fixed start: the same
//              with theta_ref = fixed_target_deg = 30 deg. `initial_states`
//              overrides it (5 numbers per episode, p in bar gauge).
// Grid:        36 targets evenly spaced in [-50 deg, 50 deg] (docs/design.md §8),
//              each from the start at rest.
// Reward:      -(theta - theta_ref)^2 [rad^2] (informational).
// Termination: never (the stops keep theta in range).
// Truncation:  after max_episode_steps = 100 (10 s, docs/design.md §8).
// Success:     over the final 2 s (success_window_s) of the true state,
//              e = theta - theta_ref: |mean e| <= 1 deg and std e <= 1 deg
//              (success_tolerance_deg; population std).
#ifndef DEMOGYM_ENVS_MUSCLE_ARM_H_
#define DEMOGYM_ENVS_MUSCLE_ARM_H_

#include <memory>

#include "envs/common/bullet_world.h"
#include "envs/common/env.h"
#include "envs/muscle_pneumatics.h"

namespace demogym {

class MuscleArmEnv : public Env {
 public:
  explicit MuscleArmEnv(const Options& options);

  const MuscleArmParams& params() const { return params_; }
  double pwm_period() const { return pwm_period_; }
  double initial_pressure_bar() const { return initial_pressure_bar_; }
  double target_range() const { return target_range_; }  // [rad]
  // Chamber i (0: muscle 1, 1: muscle 2): absolute pressure [Pa] and mass [kg].
  const ChamberState& chamber(int i) const { return chambers_[i]; }
  // Since the episode start: mass that entered chamber i [kg] and the time
  // its inlet / exhaust valve was open [s].
  double mass_in(int i) const { return mass_in_[i]; }
  double inlet_open_time(int i) const { return inlet_open_[i]; }
  double exhaust_open_time(int i) const { return exhaust_open_[i]; }

  // [0, 0, p0, p0, fixed_target_deg]: at rest, equal pressures.
  Eigen::VectorXd FixedInitialState() const override;
  // 36 targets evenly spaced in [-50 deg, 50 deg], from the start at rest.
  std::vector<Eigen::VectorXd> ExecutionGrid() const override;

 protected:
  void SetPlantState(const Eigen::Ref<const Eigen::VectorXd>& state) override;
  void AdvancePlant(const Eigen::Ref<const Eigen::VectorXd>& action) override;
  void ReadPlantState(Eigen::Ref<Eigen::VectorXd> state) const override;
  void Observe(const Eigen::Ref<const Eigen::VectorXd>& state,
               Eigen::Ref<Eigen::VectorXd> obs) const override;
  void PostprocessObservation(Eigen::Ref<Eigen::VectorXd> obs) const override;
  double Reward(const Eigen::Ref<const Eigen::VectorXd>& state,
                const Eigen::Ref<const Eigen::VectorXd>& action) const override;
  bool IsSuccess(const Eigen::Ref<const Eigen::MatrixXd>& window) const override;
  Eigen::VectorXd SampleInitialState(Rng* rng) const override;

 private:
  // Valve flow into both chambers over `h` at the volumes of angle `theta`.
  void FlowChambers(double theta, ValveCommand v1, ValveCommand v2, double h);

  MuscleArmParams params_;
  double pwm_period_ = 0.1;
  double initial_pressure_bar_ = 3.0;
  double target_range_ = 50.0 * M_PI / 180.0;
  double fixed_target_ = 30.0 * M_PI / 180.0;
  double success_tolerance_ = M_PI / 180.0;
  double theta_ref_ = 0.0;
  ChamberState chambers_[2];
  double mass_in_[2] = {0, 0};
  double inlet_open_[2] = {0, 0};
  double exhaust_open_[2] = {0, 0};
  std::unique_ptr<BulletWorld> world_;
  Eigen::VectorXd q_, qdot_, tau_;
};

std::unique_ptr<Env> MakeMuscleArmReach(const Options& options);

}  // namespace demogym

#endif  // DEMOGYM_ENVS_MUSCLE_ARM_H_
