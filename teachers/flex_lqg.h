// flex-lqg: point-to-point reach of FlexArm-v0 (task reach) by LQG on the
// linearised reference model (docs/design.md §4.4, §5; docs/decisions.md
// "FlexArm reach").
//
// Model: at a hub angle theta2 (theta1 is a symmetry) the reference model
// linearises to M qdd + D qd + K q = B Kt u (envs/flexarm_reference.h); with
// x = [q; qd] (4N + 4 states), dx/dt = A x + B_u u, discretised by a zero-order
// hold over dt = 0.01 s. K is zero on the hubs, so the model holds in absolute
// hub angles: the goal x* = (hubs at the targets, straight, at rest) is an
// equilibrium under u = 0.
// Measurements y = [theta1, theta2, a1, a2]: the encoder angles and the tip
// accelerometers a = Ja qdd = Ja M^-1 (B Kt u - K q - D qd) with Ja the rows
// n_tip . J(q*) (envs/flexarm_kinematics.h); a reading carries the previous
// action (y_k = C x_k + D u_{k-1}). The hub rates of the observation are not
// used.
// Regulator: discrete LQR u = -K_lqr (x_hat - x*), cost per step
//   sum_i (e_i / angle_tol)^2 + sum_k (d_k / tip_tol)^2 + (v_k / tip_rate_tol)^2
//   + |u / voltage_scale|^2,
// e_i the hub errors, d_k = Ja_k (q - q*) and v_k = Ja_k qd the tip
// displacements and velocities normal to the links; clipped to +-5 V.
// Observer: steady-state Kalman filter (current-estimate form, x_hat_k|k),
// measurement noise the env's own: encoder step^2 / 12 on the angles
// (uniform quantisation), accel_noise_std^2 on a1, a2; process noise an
// input disturbance of std input_noise_v on each drive.
// Both gains come from our discrete Riccati solver (core/riccati.h); the
// sampled model and the filter gain are envs/flexarm_observer.h's, which
// FlexArm-v0's observe_estimate runs at theta2 = 0.
// Gain scheduling: one design per schedule_step_deg of theta2 across the
// stop range; the design nearest the estimated theta2 acts (0: one design,
// at theta2 = 0).
// Settled phase: once both estimated hub errors are within settle_error_deg
// and the estimated hub rates within settle_rate_deg_s, a second set of
// designs acts whose filter assumes a smaller drive disturbance
// (settled_input_noise_v): less gain from the encoder's quantisation steps and
// the accelerometer noise to the drives, so a quieter hold; a hub error beyond
// 3 x settle_error_deg returns to the move designs. The final second of a
// reach is otherwise set by that noise fed back (docs/decisions.md "FlexArm
// reach: vibration in the settled phase").
// feedback = hub: the comparison "LQR on the hub angles alone": the same
// model, cost on the hub errors and hub rates only (rate scale tip_rate_tol
// at 1 m), filter on [theta1, theta2] only (no accelerometers), one phase
// unless settle_error_deg is given. A PD
// designed on the rigid two-link model instead is unstable at dt = 0.01 s:
// the direct-drive hub (J_h1 = 1.2e-4 kg m^2) behind the stiff root spring
// cannot take the rate gain a 5 s reach needs (docs/decisions.md "FlexArm
// reach").
// feedback = zv: the second comparison, input shaping and a PD on the hubs
// (no filter, no accelerometers): a minimum-jerk move shaped by ZV shapers on
// the first two free-hub modes, rigid-arm feedforward and a low-gain PD on
// low-passed hub rates (FlexZvPd in flex_lqg.cc).
#ifndef DEMOGYM_TEACHERS_FLEX_LQG_H_
#define DEMOGYM_TEACHERS_FLEX_LQG_H_

#include <memory>

#include "teachers/common/teacher.h"

namespace demogym {

TeacherSpec FlexLqgSpec();
std::unique_ptr<Controller> MakeFlexLqg(const Env& env, const Options& options);

}  // namespace demogym

#endif  // DEMOGYM_TEACHERS_FLEX_LQG_H_
