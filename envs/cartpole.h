// Cart-pole swing-up (seed 001, chapter 4 and appendix A.1).
//
// Plant: a cart of mass M = 1 kg on a horizontal rail and a uniform bar of
// mass m = 0.1 kg and length L = 1 m (centre of mass l = 0.5 m, I = m L^2 / 12)
// hinged on it, g = 9.81 m/s^2, no friction. Simulated in Bullet as a
// fixed-base btMultiBody: link 0 prismatic along +x (the cart), link 1
// revolute about +y (the bar), 1 ms internal steps, 10 ms control period.
// Equations it must reproduce: seed 001 eq. (4.1), see cartpole_reference.h.
//
// State:       [x, xdot, theta, thetadot]  (m, m/s, rad, rad/s); theta = 0 is
//              upright, pi hanging; positive theta tilts the bar towards +x.
// Observation: the state with theta wrapped to [0, 2 pi) (option angle_wrap:
//              two_pi | pi -> (-pi, pi] | none), plus sensor noise if asked.
// Action:      cart force F in [-force_limit, force_limit] = [-20, 20] N;
//              outside values are clipped (info action_clipped).
// Start state: [x, xdot, theta, thetadot] = [r3, r4, pi + r1, r2] with
//              r ~ N(0, start_noise_std^2), start_noise_std = 1 (seed 001's
//              random demonstration starts); `initial_states` overrides it.
// Reward:      cos(theta) (SwingUp); cos(theta) - (x / track_limit)^2 (Home).
// Termination: SwingUp never (infinite track); Home when |x| > 2.4 m.
// Truncation:  after max_episode_steps (3000 = 30 s SwingUp, 4000 = 40 s Home,
//              the execution durations of docs/design.md §8).
// Success:     over the final 10 s (success_window_s) of the true state,
//              SwingUp: |mean(cos theta - 1)| <= 0.01 and |mean thetadot| <= 0.1;
//              Home: |mean(cos theta - 1)|, |mean thetadot|, |mean x|,
//              |mean xdot| each <= 0.05. A terminated episode is a failure.
#ifndef DEMOGYM_ENVS_CARTPOLE_H_
#define DEMOGYM_ENVS_CARTPOLE_H_

#include <memory>

#include "envs/cartpole_reference.h"
#include "envs/common/bullet_world.h"
#include "envs/common/env.h"

namespace demogym {

class CartPoleEnv : public Env {
 public:
  enum class Task { kSwingUp, kSwingUpHome };

  CartPoleEnv(Task task, const Options& options);

  const CartPoleParams& params() const { return params_; }
  // [x, xdot, theta, thetadot] = [0, 0, pi, 0]: hanging at rest.
  Eigen::VectorXd FixedInitialState() const override;
  // theta0 = k * 10 deg, k = 0..35, other states 0 (docs/design.md §8).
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
  bool IsTerminal(const Eigen::Ref<const Eigen::VectorXd>& state) const override;
  bool IsSuccess(const Eigen::Ref<const Eigen::MatrixXd>& window) const override;
  Eigen::VectorXd SampleInitialState(Rng* rng) const override;

 private:
  enum class AngleWrap { kTwoPi, kPi, kNone };
  double WrapAngle(double theta) const;

  Task task_;
  CartPoleParams params_;
  AngleWrap wrap_ = AngleWrap::kTwoPi;
  double track_limit_ = 0.0;  // Home only
  double start_noise_std_ = 1.0;
  std::unique_ptr<BulletWorld> world_;
  Eigen::VectorXd tau_;
};

std::unique_ptr<Env> MakeCartPoleSwingUp(const Options& options);
std::unique_ptr<Env> MakeCartPoleSwingUpHome(const Options& options);

}  // namespace demogym

#endif  // DEMOGYM_ENVS_CARTPOLE_H_
