// Imitation of muscle-pid on MuscleArmReach-v0. Seed 003 identifies
// the PWM-driven muscle arm but has no imitation experiment, so the recipe
// follows seed 001: 10 demonstrations from random targets (theta_ref ~
// U(-50, 50) deg, start at rest), 20 s each, the demonstration sensor noise
// of 0.5 deg (docs/decisions.md), an actuator disturbance of std 0.005 held
// 1 s (power 2.5e-5, about 10 % of the teacher's RMS u of 0.048 over such
// demonstrations; 1 s as seed 001). The net sees the whole observation
// [theta, thetadot, p1, p2, theta_ref] (static: the PID's integral is not
// observed; the plant integrates u, so the P and D parts carry the task and
// the pressures hold the integrated history), 5 tansig units, and imitates
// the teacher's own output with goal 0 (the 500 epochs run out: the clean
// teacher output has no noise floor to stop at). Over demonstration seeds
// 0-2 (overlapping): 36, 35, 35 of 36 on grid36; over independent seeds 0,
// 1000, ..., 4000: 36, 28, 31, 28, 26 (docs/results/seeds.md) (imitating the applied u with goal =
// the power: 35, 34, 34; the other configurations tried are in docs/decisions.md).
#include <cmath>

#include "experiments/builtin_experiments.h"
#include "experiments/imitation.h"

namespace demogym {

Experiment MuscleBc() {
  constexpr double kDeg = M_PI / 180.0;
  ImitationSpec s;
  s.env_id = "MuscleArmReach-v0";
  s.teacher = "muscle-pid";
  s.demos = 10;
  s.demo_duration_s = 20;
  s.init = "random";
  s.sensor_noise_deg = 0.5;
  s.actuator_noise_power = 2.5e-5;
  s.actuator_noise_hold_s = 1.0;
  s.hidden = {5};
  s.target = "teacher";
  s.goal = 0;
  // the pictures' map: u over the error theta_ref - theta in [-60, 60] deg
  // (theta_ref = 0) and theta_dot, at the demonstrations' start pressures
  s.teacher_map = {{"theta", 60 * kDeg, -60 * kDeg, 121},
                   {"theta_dot", -2.0, 2.0, 81},
                   {{"theta_ref", 0.0}},
                   {"p1", "p2"}};
  return ImitationExperiment("muscle-bc", "source 003 system, source 001 recipe", "",
                             ">= 30/36", s);
}

}  // namespace demogym
