// muscle-pid: PID with anti-windup on the angle error of MuscleArmReach-v0
// (docs/design.md §5).
//
// Input: the observation [theta, thetadot, p1, p2, theta_ref] (noisy theta,
// thetadot; theta_ref exact). With e = theta_ref - theta and the integral
// state I (in units of u),
//   v = kp e + I - kd thetadot,        u = sat_[-1, 1](v),
// the derivative taken on the measured rate (thetadot, so a new target does
// not kick; theta_ref is constant in an episode, so -thetadot = de/dt).
// Anti-windup (option anti_windup):
//   clamping (default): I += ki e dt only while v is inside [-1, 1] or the
//     error drives it back inside (conditional integration);
//   back_calculation:   I += (ki e + (u - v) / tracking_time) dt.
// The integral starts at 0 every episode (Controller::Reset).
// The plant integrates u (the PWM fills one muscle and vents the other for
// as long as u != 0) and is heavily damped (b = 10 N m s/rad): P alone holds
// the arm still with the valves closed at e = 0; the integral term trims the
// final-window bias the sensor noise leaves (worst |mean e| at 1 deg noise
// 0.75 deg with ki = 0.5, 1.03 deg and one miss in 108 with ki = 0). Gains tuned on the env
// (grid36, 10 s, three noise seeds per level; docs/decisions.md "Muscle arm"):
//   kp = 1 1/rad, ki = 0.5 1/(rad s), kd = 0.5 s/rad:
//   no noise 36/36 (worst |mean e| 0.05 deg), sensor_noise_deg 0.5 (the
//   demonstration level) 108/108 (worst |mean e| 0.38 deg, std e 0.32 deg),
//   sensor_noise_deg 1: 108/108 (0.75 deg, 0.64 deg).
// With |e| <= 50 deg and kp = 1 the output rarely saturates, so the two
// anti-windup schemes give the same grid results; they differ for larger
// kp (tests/teachers/muscle_pid_test.cc).
#ifndef DEMOGYM_TEACHERS_MUSCLE_PID_H_
#define DEMOGYM_TEACHERS_MUSCLE_PID_H_

#include <memory>

#include "teachers/common/teacher.h"

namespace demogym {

TeacherSpec MusclePidSpec();
std::unique_ptr<Controller> MakeMusclePid(const Env& env, const Options& options);

}  // namespace demogym

#endif  // DEMOGYM_TEACHERS_MUSCLE_PID_H_
