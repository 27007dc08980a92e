// Imitation of flex-lqg on FlexArm-v0's task reach (docs/decisions.md
// "FlexArm imitation"). Source 002 identifies the arm and has no imitation
// experiment, so the recipe is the others': random targets (theta1* ~
// U(-25, 25) deg, theta2* ~ U(-50, 50) deg, from rest), whole 6 s episodes,
// the env's own encoder and accelerometer noise, an actuator disturbance of
// std 0.05 V held 0.1 s (power 2.5e-4 V^2 s) for varied states, the
// teacher's own output as the label (goal 0).
// Features: the env's own filter estimate (option observe_estimate,
// envs/flexarm_observer.h: flex-lqg's steady-state Kalman filter at theta2 =
// 0, run in the env on the noisy measurements and the applied voltages) of
// the 28 states, the hub angles relative to the targets, and the targets:
// flex-lqg's action is -K(theta2) (x_hat - x*), nearly a linear map of these
// inputs, where a net on the measurement history limit-cycled
// (docs/decisions.md "FlexArm imitation: the observer in the observation").
// Net: one tansig layer of 2 (one unit per motor) started at the data's
// least-squares linear map (net_init linear, learners/linear_start.h): a
// softly saturated linear law, as the teacher is an LQG clipped at the motors'
// limits; a 10-unit net from Nguyen-Widrow fitted the transients and left
// offsets at the goal (docs/decisions.md "FlexArm imitation: a linear
// start"). DAgger: 4 rounds at beta linear:4.
// Teacher: flex-lqg with one filter throughout (settle_error_deg 0): its
// settled phase acts on a lower-bandwidth filter the pupil's observer is not
// (docs/decisions.md "FlexArm imitation: the observer in the observation").
#include <cmath>
#include <string>
#include <vector>

#include "experiments/builtin_experiments.h"
#include "experiments/dagger.h"
#include "experiments/imitation.h"

namespace demogym {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kActuatorPower = 2.5e-4;  // (0.05 V)^2 x 0.1 s
constexpr double kActuatorHold = 0.1;
constexpr int kSegments = 6;  // FlexArm-v0's default: 4N + 4 = 28 states
constexpr int kHidden = 2;    // = the motors

// flex-lqg whose filter is the env's observer throughout (no settled phase)
Options OneFilterTeacher() { return {{"settle_error_deg", 0.0}}; }

}  // namespace

std::vector<std::string> FlexArmEstimateInputs() {
  std::vector<std::string> q = {"theta1"};
  for (int j = 1; j <= kSegments; ++j) q.push_back("phi" + std::to_string(j));
  q.push_back("theta2");
  for (int j = 1; j <= kSegments; ++j) q.push_back("psi" + std::to_string(j));
  std::vector<std::string> inputs;
  for (const std::string& name : q) {
    inputs.push_back(name + (name == "theta1" || name == "theta2" ? "_error_est" : "_est"));
  }
  for (const std::string& name : q) inputs.push_back(name + "_dot_est");
  inputs.insert(inputs.end(), {"theta1_target", "theta2_target"});
  return inputs;
}

Experiment FlexArmBc() {
  ImitationSpec s;
  s.env_id = "FlexArm-v0";
  s.teacher = "flex-lqg";
  s.teacher_options = OneFilterTeacher();
  s.env_options = {{"task", std::string("reach")}, {"observe_estimate", true}};
  s.demos = 20;
  s.demo_duration_s = 6;
  s.init = "random";
  s.actuator_noise_power = kActuatorPower;
  s.actuator_noise_hold_s = kActuatorHold;
  s.hidden = {kHidden};
  s.inputs = FlexArmEstimateInputs();
  s.target = "teacher";
  s.goal = 0;
  s.epochs = 100;  // 68 weights on 12,000 samples: about 9 ms an epoch
  s.restarts = 1;
  s.net_init = "linear";
  // the pictures' map: u over the hub-1 angle and rate, targets 0
  // (21 x 17: each point is an env with its teacher, 19 Riccati designs; 101 x 81 took
  // about 2.5 min)
  s.teacher_map = {{"theta1", -25 * kDeg, 25 * kDeg, 21},
                   {"theta1_dot", -1.0, 1.0, 17},
                   {{"theta1_target", 0.0}, {"theta2_target", 0.0}},
                   {}};
  return ImitationExperiment("flexarm-bc", "source 002 rig, the other experiments' recipe", "",
                             ">= 30/36", s);
}

Experiment FlexArmDagger() {
  DaggerSpec s;
  s.env_id = "FlexArm-v0";
  s.teacher = "flex-lqg";
  s.teacher_options = OneFilterTeacher();
  s.env_options = {{"task", std::string("reach")},
                   {"observe_estimate", true},
                   {"actuator_noise_power", kActuatorPower},
                   {"actuator_noise_hold_s", kActuatorHold}};
  s.init = "random";
  s.init_episodes = 10;
  s.init_duration_s = 6;
  s.rounds = 4;
  s.beta_schedule = "linear:4";
  s.episodes_per_round = 10;
  s.duration_s = 6;
  s.hidden = {kHidden};
  s.inputs = FlexArmEstimateInputs();
  s.epochs = 100;
  s.restarts = 1;
  s.round_epochs = 100;  // warm started from the previous round (40 underfit the aggregate)
  s.round_restarts = 1;
  s.net_init = "linear";
  s.validation_episodes = 30;
  return DaggerExperiment("flexarm-dagger", "DAgger in flexarm-bc's setting", "", ">= 30/36", s);
}

}  // namespace demogym
