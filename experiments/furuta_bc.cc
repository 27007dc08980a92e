// Imitation of furuta-energy-lqr. Seed 000 identifies the Furuta
// pendulum but has no imitation experiment, so the recipe follows seed 001:
// 10 demonstrations from random starts (beta0 ~ U(-pi, pi), rates ~ N(0,
// 0.1^2)), 15 s each, 1 deg sensor noise, an actuator disturbance of std
// 0.02 N m held 1 s (power 4e-4 N^2 m^2, about 10 % of the teacher's RMS
// torque of 0.19 N m over such demonstrations), goal = that power, one
// tansig layer of 10, LM, 500 epochs, best of 5 restarts. Choices, measured
// on grid36 over collect/training seeds (docs/decisions.md):
// - the net imitates the teacher's own output, which the dataset records
//   beside the applied torque; imitating the applied torque, as seed 001,
//   gives 24-30/36 (30 s demos, seeds 0-2): the held disturbance is
//   correlated with the state and blurs the law;
// - 15 s demos (35, 34, 33, 31, 33 for seeds 0-4, which share 9 of their
//   10 demonstrations; over independent seeds 0, 1000, ..., 4000: 35, 35,
//   34, 12, 10, docs/results/seeds.md): with 30 s, 85 % of the
//   samples are balancing and the swing from near hanging is learnt by
//   chance (36 and 10 for seeds 0, 1; 20 s: 27, 36);
// - 10 hidden units (5 reach 0-28/36); alpha and the rates as they are and
//   beta as sin/cos (beta wraps at hanging, where the swing law is smooth in
//   sin/cos).
#include <cmath>

#include "experiments/builtin_experiments.h"
#include "experiments/imitation.h"

namespace demogym {

Experiment FurutaBc() {
  ImitationSpec s;
  s.env_id = "FurutaSwingUp-v0";
  s.teacher = "furuta-energy-lqr";
  s.demos = 10;
  s.demo_duration_s = 15;
  s.init = "random";
  s.sensor_noise_deg = 1.0;
  s.actuator_noise_power = 4e-4;
  s.hidden = {10};
  s.inputs = {"alpha", "alpha_dot", "sin(beta)", "cos(beta)", "beta_dot"};
  s.target = "teacher";
  // the pictures' map: the torque over (beta, beta_dot) at alpha = alpha_dot = 0
  s.teacher_map = {{"beta", 0.0, 2 * M_PI, 121}, {"beta_dot", -8.0, 8.0, 81}, {}, {}};
  return ImitationExperiment("furuta-bc", "source 000 system, source 001 recipe", "",
                             ">= 30/36", s);
}

}  // namespace demogym
