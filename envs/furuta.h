// Furuta (rotary inverted) pendulum swing-up, seed 000 ("The Furuta pendulum
// setup", "Equations of motion using the Lagrangian method", Table 1).
//
// Plant: an arm driven by a motor about the vertical axis and a pendulum
// hinged at the arm tip, swinging about the arm's long axis. Table 1
// defaults: motor-encoder inertia J_me = 6.75e-6 kg m^2; arm a uniform rod
// m_l1 = 0.27 kg, l1 = 0.205 m about its end; pendulum a uniform rod
// m_l2 = 0.09 kg, l2 = 0.208 m plus a tip point mass M = 0.05 kg at its end;
// g = 9.81 m/s^2; viscous friction b1 = 0.003 (arm), b2 = 0.00088
// (pendulum) N m s/rad. Every parameter is an option. The equations it must
// reproduce (the seed's Lagrangian with constants a, b, c, d of eqs.
// (22)-(25); a = 9.6725e-3, b = 3.46112e-3, c = 4.0508e-3 kg m^2,
// d = 0.1938456 N m) are in furuta_reference.h.
//
// Bullet model: fixed-base btMultiBody, gravity along -z, 1 ms internal steps
// (physics_dt), 20 ms control period.
//   link 0 (arm): revolute about +z at the base origin; mass m_l1, COM at
//     (l1/2, 0, 0), COM inertia diag(I_x, m_l1 l1^2/12, m_l1 l1^2/12 + J_me - eps)
//     (I_x, about the arm's axis, never excited: 1e-3 m_l1 l1^2/12).
//     About the pivot: m_l1 l1^2/3 + J_me - eps.
//   link 1 (pendulum + tip mass): revolute about +x (the arm's long axis) at
//     the arm tip (l1, 0, 0); mass m_p = m_l2 + M, COM on the pendulum axis
//     (+z at beta = 0) at l_c = (m_l2 l2/2 + M l2) / m_p, so that m_p l1 l_c = c
//     and m_p g l_c = d; COM inertia diag(I_perp, I_perp + eps, eps) with
//     I_perp = b - m_p l_c^2, so the pendulum's inertia about its pivot is b
//     on both perpendicular axes. The seed's rods are thin (zero inertia
//     about their long axis); Bullet gets a small eps = 1e-3 min(I_perp,
//     m_l1 l1^2/12) about the pendulum axis instead, and the eps cos^2(beta)
//     it adds to the arm row is cancelled exactly by + eps on the pendulum's
//     second axis (eps sin^2 beta) and - eps on the arm's vertical axis.
//   Hence the arm-row inertia is m_l1 l1^2/3 + J_me + m_p l1^2
//   + (m_p l_c^2 + I_perp) sin^2(beta) = a + b sin^2(beta), the coupling
//   -m_p l1 l_c cos(beta) = -c cos(beta), the pendulum inertia b and the
//   gravity torque d sin(beta): the seed's model. Rotation about +x by beta
//   maps the pendulum axis +z to (0, -sin beta, cos beta), which gives the
//   seed's sign of the coupling (eq. (6): -2 r1 r2 alphadot betadot cos beta).
//   Friction is applied explicitly as joint torques -b1 alphadot and
//   -b2 betadot at every dynamics evaluation (Bullet ignores joint damping).
// Integrator (option integrator): Bullet's own step (semi-implicit Euler,
//   first order) is too coarse at 1 ms for this pendulum (natural frequency
//   ~10 rad/s hanging, ~3x the cart-pole's): after 2 s it is off the RK4
//   reference by up to 0.04 rad (0.15 rad falling from near upright) and it
//   loses 13 % of the energy in 10 s without friction, because the
//   Coriolis/centrifugal terms are taken at the old velocity. It is exactly
//   semi-implicit Euler on the Lagrangian model (the tests check Bullet's
//   accelerations against it to 1e-8). The default, integrator = heun, keeps
//   Bullet as the forward dynamics and takes Heun's second-order step with
//   it (two articulated-body solves per 1 ms step, the shared
//   envs/common/multibody_stepper.h): errors <= 1e-4 rad after
//   2 s, shrinking ~4x per halved step, energy drift 0.004 % over 10 s.
//
// State:       [alpha, alphadot, beta, betadot] (rad, rad/s); beta = 0 is
//              upright, pi hanging; alpha is the motor angle, positive about +z.
// Observation: the state with beta wrapped to (-pi, pi]; alpha is NOT wrapped
//              (the arm may turn several times; its encoder counts on), plus
//              sensor noise if asked (beta re-wrapped after noise).
// Action:      motor torque T in [-T_max, T_max] on the arm joint [N m];
//              outside values are clipped (info action_clipped). T_max
//              (option, > 0) defaults to 0.3 N m: the furuta-energy-lqr
//              swing-up meets its target (grid36 >= 35/36, 0 and 1 deg
//              noise, Bullet and the RK4 reference) from 0.275 N m up, and
//              0.3 leaves a margin (teachers/furuta_energy_lqr.h has the
//              table; 0.2 N m gives 7/36). That is 3.9x the seed motor's
//              77.1 mN m continuous rating, at which the swing-ups tried
//              never reach the top (docs/design.md §4.2).
// Start state: [0, r1, beta0, r2] with beta0 ~ U(-pi, pi) and r ~ N(0,
//              start_velocity_std^2), start_velocity_std = 0.1 rad/s (issue
//              6's random starts, "other states small"); `initial_states`
//              overrides it. Fixed start: hanging at rest [0, 0, pi, 0].
// Reward:      cos(beta) (informational; success is the task's predicate).
// Termination: never (the arm turns freely, nothing leaves a valid region).
// Truncation:  after max_episode_steps = 1000 (20 s, docs/design.md §8's grid36
//              duration).
// Success:     over the final 5 s (success_window_s) of the true state,
//              mean |wrap(beta)| <= 0.1 rad and |mean betadot| <= 0.2 rad/s;
//              any arm angle or arm speed.
#ifndef DEMOGYM_ENVS_FURUTA_H_
#define DEMOGYM_ENVS_FURUTA_H_

#include <memory>

#include "envs/common/bullet_world.h"
#include "envs/common/env.h"
#include "envs/common/multibody_stepper.h"
#include "envs/furuta_reference.h"

namespace demogym {

class FurutaEnv : public Env {
 public:
  explicit FurutaEnv(const Options& options);

  const FurutaParams& params() const { return params_; }
  double torque_limit() const { return torque_limit_; }
  // [alpha, alphadot, beta, betadot] = [0, 0, pi, 0]: hanging at rest.
  Eigen::VectorXd FixedInitialState() const override;
  // beta0 = k * 10 deg, k = 0..35, other states 0 (docs/design.md §8).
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
  FurutaParams params_;
  double torque_limit_ = 0.3;
  double start_velocity_std_ = 0.1;
  std::unique_ptr<BulletWorld> world_;
  std::unique_ptr<MultibodyStepper> stepper_;
};

std::unique_ptr<Env> MakeFurutaSwingUp(const Options& options);

}  // namespace demogym

#endif  // DEMOGYM_ENVS_FURUTA_H_
