// Imitation of flex-lqg on FlexArm-v0's task reach (docs/decisions.md
// "FlexArm imitation"). Source 002 identifies the arm and has no imitation
// experiment, so the recipe is the others': random targets (theta1* ~
// U(-25, 25) deg, theta2* ~ U(-50, 50) deg, from rest), whole 6 s episodes,
// the env's own encoder and accelerometer noise, an actuator disturbance of
// std 0.05 V held 0.1 s (power 2.5e-4 V^2 s) for varied states, the
// teacher's own output as the label (goal 0).
// Features: the whole observation [theta1, theta1_dot, theta2, theta2_dot,
// a1, a2, theta1*, theta2*] and the measurements the teacher's observer
// filters, theta1, theta2, a1, a2, at each of the kHistory - 1 steps before
// (inputs NAME[-k], learners/features.h): the teacher's Kalman estimate is a
// function of that history, which a net of the current observation alone
// cannot copy (docs/decisions.md "FlexArm imitation").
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
// observations an action reads: the current one and the 23 before (0.23 s)
constexpr int kHistory = 24;
constexpr int kHidden = 5;

}  // namespace

std::vector<std::string> FlexArmHistoryInputs() {
  std::vector<std::string> inputs = {"theta1", "theta1_dot", "theta2",        "theta2_dot",
                                     "a1",     "a2",         "theta1_target", "theta2_target"};
  for (int k = 1; k < kHistory; ++k) {
    for (const char* name : {"theta1", "theta2", "a1", "a2"}) {
      inputs.push_back(std::string(name) + "[-" + std::to_string(k) + "]");
    }
  }
  return inputs;
}

Experiment FlexArmBc() {
  ImitationSpec s;
  s.env_id = "FlexArm-v0";
  s.teacher = "flex-lqg";
  s.env_options = {{"task", std::string("reach")}};
  s.demos = 20;
  s.demo_duration_s = 6;
  s.init = "random";
  s.actuator_noise_power = kActuatorPower;
  s.actuator_noise_hold_s = kActuatorHold;
  s.hidden = {kHidden};
  s.inputs = FlexArmHistoryInputs();
  s.target = "teacher";
  s.goal = 0;
  s.epochs = 100;  // 517 weights on 12,000 samples: about 1 s an epoch
  s.restarts = 1;
  // the pictures' map: u over the hub-1 angle and rate, targets 0
  s.teacher_map = {{"theta1", -25 * kDeg, 25 * kDeg, 101},
                   {"theta1_dot", -1.0, 1.0, 81},
                   {{"theta1_target", 0.0}, {"theta2_target", 0.0}},
                   {}};
  return ImitationExperiment("flexarm-bc", "source 002 rig, the other experiments' recipe", "",
                             ">= 30/36", s);
}

Experiment FlexArmDagger() {
  DaggerSpec s;
  s.env_id = "FlexArm-v0";
  s.teacher = "flex-lqg";
  s.env_options = {{"task", std::string("reach")},
                   {"actuator_noise_power", kActuatorPower},
                   {"actuator_noise_hold_s", kActuatorHold}};
  s.init = "random";
  s.init_episodes = 10;
  s.init_duration_s = 6;
  s.rounds = 3;
  s.episodes_per_round = 10;
  s.duration_s = 6;
  s.hidden = {kHidden};
  s.inputs = FlexArmHistoryInputs();
  s.epochs = 100;
  s.restarts = 1;
  s.round_epochs = 100;  // warm started from the previous round (40 underfit the aggregate)
  s.round_restarts = 1;
  s.validation_episodes = 30;
  return DaggerExperiment("flexarm-dagger", "DAgger in flexarm-bc's setting", "", ">= 30/36", s);
}

}  // namespace demogym
