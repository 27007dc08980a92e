// furuta-energy-lqr: seed 000's swing-up ("catching mode") and LQR catch
// about the upright for FurutaSwingUp-v0 (docs/design.md §4.2, §5), and, by option
// mode, the seed's tracking mode, its open-loop MLPrS excitation and its
// mixed open/closed-loop identification sequence (see "Modes" below).
//
// Observation s = [alpha, alphadot, beta, betadot], beta wrapped, beta = 0
// upright. Model constants a, b, c, d and frictions b1, b2 from the env's
// parameters (furuta_reference.h). Pendulum energy, 0 upright at rest:
//   E = 1/2 b betadot^2 + d (cos beta - 1).
// Swing (partial feedback linearisation in arm-acceleration space). A desired
// arm acceleration pumps the pendulum energy while a spring-damper on the arm
// keeps the arm's angle and speed bounded, so that the arm is nearly at rest
// when the pendulum arrives at the top (docs/design.md §4.2: with plain pumping the arm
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
// 0.5 (docs/design.md §4.2's upper bound).
//
// Modes (option mode; seed 000 "Open and closed loop experiments",
// "Training and validation data obtained"). Time is counted in controller
// steps k (one per Act, k = 0 at Reset), t = k dt with dt the env's control
// period (0.02 s); every mode is a pure function of the observations and the
// episode seed given to Reset.
//   swing  the swing-up and catch above (the default).
//   track  as swing; once the catch has held for track_delay_s without a
//          release (n_d = round(track_delay_s / dt) consecutive caught
//          steps), the arm follows
//            alpha_ref(t) = alpha_c + A sin(w t),  w = 2 pi f,
//          t counted from the first tracking step, alpha_c = the observed
//          arm angle at that step (A = amplitude = 0.5 rad, f = frequency =
//          0.2 Hz: seed 000 gives no values). With feedforward (default):
//          the linearised model's steady response to alpha_ref,
//            beta_ref = Im(C e^{i w t}),  C = c A w^2 / (b w^2 + d - i b2 w),
//            T_ff = -a A w^2 sin(w t) + c w^2 beta_ref + b1 A w cos(w t),
//            T = T_ff - K [alpha - alpha_ref, alphadot - alphadot_ref,
//                          beta - beta_ref, betadot - betadot_ref];
//          feedforward = false: T = -K [alpha - alpha_ref, alphadot -
//          alphadot_ref, beta, betadot]. K is the catch gain. A release
//          (|beta| > release_angle) ends the tracking; the next catch waits
//          n_d steps again and restarts at t = 0 with a new alpha_c.
//          Measured (Bullet env, from hanging, RMS over 25 s after the first
//          period): 0.0005 rad without noise, 0.049 rad with 1 deg sensor
//          noise, max |beta| 0.05 rad; without feedforward 0.20 rad (the
//          weak arm weight of Q lags the reference).
//   mlprs  open loop: a multi-level pseudo-random torque (seed 000's
//          identification excitation, MLPrS). Levels
//            L_i = level_max (2 i - (n - 1)) / (n - 1),  i = 0 .. n - 1,
//          n = levels = 5, level_max = 0.1 N m (default min(0.1, T_max);
//          must be <= T_max). Each hold draws, from the teacher's own stream
//          Rng(episode seed, Stream::kTeacher), a level uniformly among the
//          levels other than the current one (so every hold ends in a
//          visible switch; the first hold of an episode draws among all) and
//          a length uniformly in {hold_min, ..., hold_max} control steps
//          (defaults 5 .. 25 = 0.1 .. 0.5 s, mean 15 steps: 3.3 switches per
//          second, inside the 1 - 6 Hz band seed 000 explored). Same seed ->
//          the same signal, bit for bit.
//          Arm guard (the seed warns that the open-loop experiment must be
//          supervised): with the arm's stopping angle under the weakest
//          non-zero level L_min acting on the largest arm-row inertia a + b,
//            alpha_stop = alpha + alphadot |alphadot| / (2 D),
//            D = L_min / (a + b),
//          the guard is active while |alpha_stop| > guard_angle (1.5 rad).
//          Then a hold whose level is zero or pushes outwards
//          (L sign(alpha_stop) >= 0) is cut short and a new hold is drawn
//          among the levels that push back (L sign(alpha_stop) < 0, the
//          current one excluded unless it is the only one), and a hold that
//          ends draws among those too. The torque is therefore always one of
//          the declared levels; the guard only restricts which. The pendulum
//          swings freely. With the defaults, over 20 episodes x 60 s from
//          hanging: max |alpha| 2.45 rad (< pi), guard active on 38 % of the
//          steps (the arm is nearly a free integrator: b1 = 0.003 gives a
//          3 s velocity time constant, so any open-loop torque drifts it),
//          pendulum up to |betadot| 9.8 rad/s.
//   mixed  seed 000's identification sequence: mlprs for the first mlprs_s
//          seconds (50 s, the seed's open-loop 0 - 50 s), then swing-up and
//          catch (the seed's 50 - 100 s), then, once caught for
//          track_delay_s, tracking as in track until the episode ends (the
//          seed's 100 - 115 s). Phase lengths: mlprs exactly
//          round(mlprs_s / dt) steps; the swing-up as long as it takes (the
//          swing starts from whatever the excitation left: arm within +-pi,
//          pendulum swinging; 5 - 12 s including track_delay_s in the
//          tests); tracking for the rest. Episodes must be long enough,
//          e.g. --duration 90.
// status() reports the phase (mlprs, swing, catch, track), the mlprs level,
// hold and guard, and the tracking reference, for tests and plots.
#ifndef DEMOGYM_TEACHERS_FURUTA_ENERGY_LQR_H_
#define DEMOGYM_TEACHERS_FURUTA_ENERGY_LQR_H_

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "core/random.h"
#include "envs/furuta_reference.h"
#include "teachers/common/teacher.h"

namespace demogym {

enum class FurutaTeacherMode { kSwing, kTrack, kMlprs, kMixed };
enum class FurutaTeacherPhase { kMlprs, kSwing, kCatch, kTrack };

// The constants of the header comment (options of the same names).
struct FurutaEnergyLqrConstants {
  // swing and catch
  double k_e = 60, e_ref = 0.35, k_v = 4, k_p = 5, u_max = 60, kick_rate = 1, kick_energy = 0.01;
  double catch_angle = 0.4, catch_energy = 0.3, release_angle = 1.5, t_max = 0.3;
  // modes
  FurutaTeacherMode mode = FurutaTeacherMode::kSwing;
  double dt = 0.02;  // control period [s], from the env
  double amplitude = 0.5, frequency = 0.2, track_delay_s = 3.0;
  bool feedforward = true;
  int levels = 5;
  double level_max = 0.1;
  int hold_min = 5, hold_max = 25;
  double guard_angle = 1.5, mlprs_s = 50.0;
};

// What the teacher did at its last Act.
struct FurutaTeacherStatus {
  FurutaTeacherPhase phase = FurutaTeacherPhase::kSwing;
  int64_t steps = 0;       // Act calls since Reset
  bool guard = false;      // mlprs: the current hold was drawn (or cut) by the guard
  int level = -1;          // mlprs: index of the current level
  int hold_length = 0;     // mlprs: drawn length of the current hold [steps]
  int64_t holds = 0;       // mlprs: holds started since Reset
  double alpha_ref = 0;    // track: the reference of this step (phase kTrack)
  double alpha_c = 0;      // track: centre of the current tracking
  int64_t track_step = 0;  // track: k of this step, counted from the tracking start
};

class FurutaEnergyLqr : public Controller {
 public:
  FurutaEnergyLqr(const FurutaParams& p, const FurutaEnergyLqrConstants& k,
                  const Eigen::RowVector4d& gain);

  void Reset(uint64_t episode_seed) override;
  void Act(const Eigen::Ref<const Eigen::VectorXd>& obs,
           Eigen::Ref<Eigen::VectorXd> action) override;

  const FurutaTeacherStatus& status() const { return status_; }
  // The mlprs levels L_0 < ... < L_{n-1} [N m].
  const std::vector<double>& levels() const { return levels_; }
  const Eigen::RowVector4d& gain() const { return gain_; }

 private:
  double SwingTorque(const Eigen::Vector4d& s, double energy) const;
  double TrackTorque(const Eigen::Vector4d& s);
  double MlprsTorque(const Eigen::Vector4d& s);
  // Starts a hold: direction 0 draws among all levels but the current one,
  // +-1 among those of that sign.
  void DrawHold(int direction, bool guard);

  FurutaParams p_;
  FurutaEnergyLqrConstants k_;
  Eigen::RowVector4d gain_;
  std::vector<double> levels_;
  double guard_decel_ = 0;  // D [rad/s^2]
  int64_t mlprs_steps_ = 0, track_delay_steps_ = 0;
  Rng rng_;
  FurutaTeacherStatus status_;
  bool caught_ = false;
  bool tracking_ = false;
  int64_t caught_steps_ = 0;
  int hold_left_ = 0;
};

TeacherSpec FurutaEnergyLqrSpec();
std::unique_ptr<Controller> MakeFurutaEnergyLqr(const Env& env, const Options& options);

// The catch gain on s = [alpha, alphadot, beta, betadot] for the model `p`.
Eigen::RowVector4d FurutaLqrGain(const FurutaParams& p, const Eigen::Vector4d& q_diag, double r);

// The linearised reference model at the upright, dx/dt = A x + B T.
void FurutaLinearUpright(const FurutaParams& p, Eigen::MatrixXd* A, Eigen::MatrixXd* B);

}  // namespace demogym

#endif  // DEMOGYM_TEACHERS_FURUTA_ENERGY_LQR_H_
