// Seed 001's cart-pole experiments (docs/design.md §8, seed 001 tables 5.2
// and 5.3): one recipe, one record per table row. Teacher 1 (bangbang-pd on
// CartPoleSwingUp-v0) from the fixed start, its nets seeing (theta,
// theta_dot); teacher 2 (energy-lqr on CartPoleSwingUpHome-v0), its nets
// seeing the whole observation. One tansig hidden layer of 5, 500 epochs.
// The actuator disturbance is held 1 s (docs/design.md §8) except in the two
// sensitivity rows at the end.
#include <cmath>

#include "experiments/builtin_experiments.h"
#include "experiments/imitation.h"

namespace demogym {
namespace {

// one row of seed 001's tables
Experiment Row(const char* name, int teacher, int demos, const char* init, double sensor_noise_deg,
               double actuator_noise_power, const char* seed_result, double seed_train_seconds = 0,
               double actuator_noise_hold_s = 1.0, const char* source = "source 001") {
  ImitationSpec s;
  s.env_id = teacher == 1 ? "CartPoleSwingUp-v0" : "CartPoleSwingUpHome-v0";
  s.teacher = teacher == 1 ? "bangbang-pd" : "energy-lqr";
  s.demos = demos;
  s.init = init;
  s.sensor_noise_deg = sensor_noise_deg;
  s.actuator_noise_power = actuator_noise_power;
  if (teacher == 1) s.inputs = {"theta", "theta_dot"};
  s.seed_train_seconds = seed_train_seconds;
  s.actuator_noise_hold_s = actuator_noise_hold_s;
  // the pictures' map: the force over (theta, theta_dot) at x = x_dot = 0 (figs 5.7/5.8)
  s.teacher_map = {{"theta", 0.0, 2 * M_PI, 121}, {"theta_dot", -8.0, 8.0, 81}, {}, {}};
  return ImitationExperiment(name, source, seed_result, "", s);
}

}  // namespace

Experiment CartPoleT1E1() { return Row("cartpole-t1-e1", 1, 5, "fixed", 1.0, 0.1, "36/36"); }
Experiment CartPoleT1E2() { return Row("cartpole-t1-e2", 1, 5, "fixed", 3.0, 0.9, "36/36"); }
Experiment CartPoleT1E3() { return Row("cartpole-t1-e3", 1, 2, "fixed", 1.0, 0.1, "36/36"); }
Experiment CartPoleT2Fixed5() {
  return Row("cartpole-t2-fixed5", 2, 5, "fixed", 0.1, 0.05, "low (fails)");
}
Experiment CartPoleT2Rand5() {
  return Row("cartpole-t2-rand5", 2, 5, "random", 0.1, 0.05, "~2/36");
}
Experiment CartPoleT2Rand10() {
  return Row("cartpole-t2-rand10", 2, 10, "random", 0.1, 0.05, "36/36", 46);
}
// The disturbance's sensitivity rows (docs/design.md §8): cartpole-t2-rand10
// with the band-limited noise's sample time Ts = 0.1 s and 0.02 s at the same
// power P = 0.05 N^2, so a held variance P / Ts of 0.5 and 2.5 N^2 (the seed
// rows keep Ts = 1 s); no seed 001 number.
Experiment CartPoleT2Rand10Ts01() {
  return Row("cartpole-t2-rand10-ts0.1", 2, 10, "random", 0.1, 0.05, "", 0, 0.1,
             "docs/design.md §8 sensitivity (Ts 0.1 s)");
}
Experiment CartPoleT2Rand10Ts002() {
  return Row("cartpole-t2-rand10-ts0.02", 2, 10, "random", 0.1, 0.05, "", 0, 0.02,
             "docs/design.md §8 sensitivity (Ts 0.02 s)");
}

}  // namespace demogym
