// furuta-energy-lqr: seed 000's swing-up ("catching mode") and LQR catch
// about the upright for FurutaSwingUp-v0 (SPEC §4.2, §5).
//
// Observation s = [alpha, alphadot, beta, betadot], beta wrapped, beta = 0
// upright. Model constants a, b, c, d and frictions b1, b2 from the env's
// parameters (furuta_reference.h). Pendulum energy, 0 upright at rest:
//   E = 1/2 b betadot^2 + d (cos beta - 1).
// Swing (partial feedback linearisation in arm-acceleration space). A desired
// arm acceleration pumps the pendulum energy while a spring-damper on the arm
// keeps the arm's angle and speed bounded, so that the arm is nearly at rest
// when the pendulum arrives at the top (SPEC §4.2: with plain pumping the arm
// spins up and the centrifugal term b sin(beta) cos(beta) alphadot^2 holds
// the pendulum out):
//   w = betadot cos(beta), except near hanging rest (E + 2d < kick_energy and
//       |w| < kick_rate): w = kick_rate sign(w), sign(0) = +1 (a start at
//       rest must move),
//   u = sat_{u_max}( -k_E (E - E_ref) w - k_v alphadot - k_p alpha ),
// and the torque that produces alphaddot = u from the EOM:
//   betaddot* = (c cos(beta) u + b sin(beta) cos(beta) alphadot^2 + d sin(beta)
//                - b2 betadot) / b,
//   T = (a + b sin^2 beta) u - c cos(beta) betaddot* + b1 alphadot
//       + 2 b sin(beta) cos(beta) alphadot betadot + c sin(beta) betadot^2,
// clipped to +-T_max (the env's). The pumping term is smooth (betadot cos beta,
// not its sign) and aims above the upright's energy (E_ref = 0.35 J, 0.9 of
// the 2d = 0.388 J the pendulum needs from hanging): whenever T saturates the
// arm recoils and takes energy from the pendulum on its way up, and the
// overshoot makes up for it; the catch takes over on arrival.
// Catch: T = sat_{T_max}(-K s) with K the LQR gain of the reference model
// linearised at the upright (our Riccati solver), Q = diag(q), R = r on
// s = [alpha, alphadot, beta, betadot]. The teacher enters the catch when
// |beta| < catch_angle and |E| < catch_energy, and leaves it (back to the
// swing) when |beta| > release_angle.
// Constants (tuned on the reference model, RK4, 1 ms, 20 ms zero-order hold,
// grid36 with 0 and 1 deg noise): k_E = 60 rad/(s J), E_ref = 0.35 J,
// k_v = 4 1/s, k_p = 5 1/s^2, u_max = 60 rad/s^2, kick_rate = 1 rad/s,
// kick_energy = 0.01 J, catch_angle = 0.4 rad,
// catch_energy = 0.3 J, release_angle = 1.5 rad, Q = diag(0.1, 0, 30, 0),
// R = 1 (K ~ [-0.3162, -0.2936, 6.850, 0.4805]). Q and R are chosen so that
// the loop is stable as sampled (20 ms zero-order hold: spectral radius 0.976
// of the discrete closed loop); weights on the rates, e.g. Q = diag(1, 1,
// 100, 1) (K ~ [-1, -1.36, 20.6, 2.53]), are Hurwitz in continuous time but
// unstable at 50 Hz (radius 6.1) and end in a bang-bang limit cycle.
// T_max: the law works for T_max from 0.25 to 0.5 N m without retuning
// (u_max is an acceleration, not scaled with T_max). grid36 successes
// (no noise, 1 deg noise) in the Bullet env, and on the reference model
// (RK4; 1 deg noise over 6 noise seeds: min):
//   0.200: 7, 9                 0.225: 28, 31 (ref 29, 26)
//   0.250: 36, 35 (ref 35, 34)  0.275: 36, 36 (ref 36, 35)
//   0.300: 36, 36 (ref 36, 35)  0.35 ... 0.5: 36, 36 (ref 36, 36)
// so the smallest T_max that meets the target (>= 35/36) in every case tried
// is 0.275 N m (0.25 meets it in Bullet but misses on the reference model
// with one noise seed); 0.3 N m, 3.9x the seed motor's 77.1 mN m continuous
// rating, is the env's default T_max. The tests check 0.3 (the default) and
// 0.5 (SPEC §4.2's upper bound).
#ifndef DEMOGYM_TEACHERS_FURUTA_ENERGY_LQR_H_
#define DEMOGYM_TEACHERS_FURUTA_ENERGY_LQR_H_

#include <Eigen/Core>
#include <memory>

#include "envs/furuta_reference.h"
#include "teachers/common/teacher.h"

namespace demogym {

TeacherSpec FurutaEnergyLqrSpec();
std::unique_ptr<Controller> MakeFurutaEnergyLqr(const Env& env, const Options& options);

// The catch gain on s = [alpha, alphadot, beta, betadot] for the model `p`.
Eigen::RowVector4d FurutaLqrGain(const FurutaParams& p, const Eigen::Vector4d& q_diag, double r);

// The linearised reference model at the upright, dx/dt = A x + B T.
void FurutaLinearUpright(const FurutaParams& p, Eigen::MatrixXd* A, Eigen::MatrixXd* B);

}  // namespace demogym

#endif  // DEMOGYM_TEACHERS_FURUTA_ENERGY_LQR_H_
