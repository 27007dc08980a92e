#include "teachers/furuta_energy_lqr.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <string>
#include <vector>

#include "core/angles.h"
#include "core/status.h"
#include "envs/furuta.h"
#include "teachers/common/lqr.h"

namespace demogym {

FurutaEnergyLqr::FurutaEnergyLqr(const FurutaParams& p, const FurutaEnergyLqrConstants& k,
                                 const Eigen::RowVector4d& gain)
    : p_(p), k_(k), gain_(gain) {
  // mlprs levels, symmetric to the bit: L_i = level_max (2 i - (n - 1)) / (n - 1)
  const int n = k_.levels;
  double weakest = k_.level_max;
  for (int i = 0; i < n; ++i) {
    levels_.push_back(k_.level_max * (2 * i - (n - 1)) / (n - 1));
    if (levels_.back() != 0) weakest = std::min(weakest, std::abs(levels_.back()));
  }
  guard_decel_ = weakest / (p_.a() + p_.b());
  mlprs_steps_ =
      k_.mode == FurutaTeacherMode::kMlprs
          ? std::numeric_limits<int64_t>::max()
          : (k_.mode == FurutaTeacherMode::kMixed ? std::llround(k_.mlprs_s / k_.dt) : 0);
  track_delay_steps_ = std::llround(k_.track_delay_s / k_.dt);
}

void FurutaEnergyLqr::Reset(uint64_t episode_seed) {
  rng_ = Rng(episode_seed, Stream::kTeacher);
  status_ = FurutaTeacherStatus();
  caught_ = false;
  tracking_ = false;
  caught_steps_ = 0;
  hold_left_ = 0;
}

void FurutaEnergyLqr::Act(const Eigen::Ref<const Eigen::VectorXd>& obs,
                          Eigen::Ref<Eigen::VectorXd> action) {
  const Eigen::Vector4d s(obs[0], obs[1], WrapPi(obs[2]), obs[3]);
  const double beta = s[2];
  const double energy = 0.5 * p_.b() * s[3] * s[3] + p_.d() * (std::cos(beta) - 1);
  double torque;
  if (status_.steps < mlprs_steps_) {
    // open-loop excitation first (mlprs; mixed for its first mlprs_s)
    status_.phase = FurutaTeacherPhase::kMlprs;
    torque = MlprsTorque(s);
  } else {
    // swing-up and catch, with tracking once the catch has settled
    if (caught_ && std::abs(beta) > k_.release_angle) caught_ = false;
    if (!caught_ && std::abs(beta) < k_.catch_angle && std::abs(energy) < k_.catch_energy) {
      caught_ = true;
    }
    if (!caught_) {
      caught_steps_ = 0;
      tracking_ = false;
      status_.phase = FurutaTeacherPhase::kSwing;
      torque = SwingTorque(s, energy);
    } else {
      const bool tracks =
          k_.mode == FurutaTeacherMode::kTrack || k_.mode == FurutaTeacherMode::kMixed;
      if (tracks && !tracking_ && caught_steps_ >= track_delay_steps_) {
        tracking_ = true;
        status_.track_step = 0;
        status_.alpha_c = s[0];
      }
      ++caught_steps_;
      if (tracking_) {
        status_.phase = FurutaTeacherPhase::kTrack;
        torque = TrackTorque(s);
        ++status_.track_step;
      } else {
        status_.phase = FurutaTeacherPhase::kCatch;
        torque = -gain_.dot(s.transpose());
      }
    }
  }
  ++status_.steps;
  action[0] = std::clamp(torque, -k_.t_max, k_.t_max);
}

double FurutaEnergyLqr::SwingTorque(const Eigen::Vector4d& s, double energy) const {
  const double a = p_.a(), b = p_.b(), c = p_.c(), d = p_.d();
  const double alpha = s[0], alpha_dot = s[1], beta = s[2], beta_dot = s[3];
  const double sb = std::sin(beta), cb = std::cos(beta);
  // pumping factor betadot cos(beta), floored near hanging rest so that a
  // start at rest moves (sign(0) = +1)
  double w = beta_dot * cb;
  if (energy + 2 * d < k_.kick_energy && std::abs(w) < k_.kick_rate) {
    w = w >= 0 ? k_.kick_rate : -k_.kick_rate;
  }
  const double u = std::clamp(
      -k_.k_e * (energy - k_.e_ref) * w - k_.k_v * alpha_dot - k_.k_p * alpha, -k_.u_max, k_.u_max);
  // the torque that gives alphaddot = u (EOM solved for betaddot first)
  const double beta_ddot = (c * cb * u + b * sb * cb * alpha_dot * alpha_dot + d * sb -
                            p_.pendulum_friction * beta_dot) /
                           b;
  return (a + b * sb * sb) * u - c * cb * beta_ddot + p_.arm_friction * alpha_dot +
         2 * b * sb * cb * alpha_dot * beta_dot + c * sb * beta_dot * beta_dot;
}

double FurutaEnergyLqr::TrackTorque(const Eigen::Vector4d& s) {
  // arm reference and, with feedforward, the linearised model's steady
  // response to it
  const double w = 2 * M_PI * k_.frequency, t = status_.track_step * k_.dt;
  const double amp = k_.amplitude, sw = std::sin(w * t), cw = std::cos(w * t);
  Eigen::Vector4d ref(status_.alpha_c + amp * sw, amp * w * cw, 0, 0);
  double feedforward = 0;
  if (k_.feedforward) {
    const std::complex<double> response =
        p_.c() * amp * w * w /
        std::complex<double>(p_.b() * w * w + p_.d(), -p_.pendulum_friction * w);
    const std::complex<double> phasor = response * std::polar(1.0, w * t);
    ref[2] = phasor.imag();
    ref[3] = w * phasor.real();
    feedforward = -p_.a() * amp * w * w * sw + p_.c() * w * w * ref[2] + p_.arm_friction * ref[1];
  }
  status_.alpha_ref = ref[0];
  return feedforward - gain_.dot((s - ref).transpose());
}

double FurutaEnergyLqr::MlprsTorque(const Eigen::Vector4d& s) {
  // guard: the arm's stopping angle under the weakest level
  const double stop = s[0] + s[1] * std::abs(s[1]) / (2 * guard_decel_);
  const int out = std::abs(stop) > k_.guard_angle ? (stop > 0 ? 1 : -1) : 0;
  if (hold_left_ <= 0) {
    DrawHold(-out, out != 0);
  } else if (out != 0 && levels_[status_.level] * out >= 0) {
    DrawHold(-out, true);  // cut short: zero or outwards
  }
  --hold_left_;
  return levels_[status_.level];
}

void FurutaEnergyLqr::DrawHold(int direction, bool guard) {
  // candidate levels, then one uniformly, then the hold length
  std::vector<int> candidates;
  for (int i = 0; i < static_cast<int>(levels_.size()); ++i) {
    if (direction != 0 && !(levels_[i] * direction > 0)) continue;
    candidates.push_back(i);
  }
  if (candidates.size() > 1) {
    candidates.erase(std::remove(candidates.begin(), candidates.end(), status_.level),
                     candidates.end());
  }
  const int pick = static_cast<int>(rng_.Uniform() * candidates.size());
  status_.level = candidates[pick];
  status_.hold_length =
      k_.hold_min + static_cast<int>(rng_.Uniform() * (k_.hold_max - k_.hold_min + 1));
  hold_left_ = status_.hold_length;
  status_.guard = guard;
  ++status_.holds;
}

void FurutaLinearUpright(const FurutaParams& p, Eigen::MatrixXd* A, Eigen::MatrixXd* B) {
  const Dynamics f = [&p](const Eigen::VectorXd& s, const Eigen::VectorXd& u) {
    return Eigen::VectorXd(FurutaDerivative(p, s, u[0]));
  };
  Linearize(f, Eigen::VectorXd::Zero(4), Eigen::VectorXd::Zero(1), A, B);
}

Eigen::RowVector4d FurutaLqrGain(const FurutaParams& p, const Eigen::Vector4d& q_diag, double r) {
  Eigen::MatrixXd A, B;
  FurutaLinearUpright(p, &A, &B);
  const Eigen::MatrixXd Q = q_diag.asDiagonal();
  const Eigen::MatrixXd R = Eigen::MatrixXd::Constant(1, 1, r);
  const Eigen::MatrixXd K = LqrGain(A, B, Q, R);
  return K.row(0);
}

TeacherSpec FurutaEnergyLqrSpec() {
  return {"furuta-energy-lqr",
          "source 000's swing-up and LQR catch: energy pumping in arm-acceleration space "
          "(partial feedback linearisation) with arm spring-damper, LQR about the upright; "
          "modes track (sinusoidal arm reference once balanced), mlprs (guarded multi-level "
          "pseudo-random torque) and mixed (mlprs, swing-up, tracking)",
          "source 000 \"Open and closed loop experiments\", \"Training and validation data "
          "obtained\"; docs/design.md §4.2, 5",
          {"FurutaSwingUp-v0"},
          {{"mode", std::string("swing"),
            "swing: swing-up + LQR catch; track: as swing, then a sinusoidal arm reference once "
            "caught for track_delay_s; mlprs: open-loop multi-level pseudo-random torque with an "
            "arm guard; mixed: mlprs for mlprs_s, then swing-up, catch and tracking"},
           {"k_E", 60.0, "energy pumping gain on the arm acceleration [rad/(s J)]"},
           {"E_ref", 0.35, "pendulum energy the swing pumps towards, above the upright's 0 [J]"},
           {"k_v", 4.0, "arm speed damping on the arm acceleration [1/s]"},
           {"k_p", 5.0, "arm angle stiffness on the arm acceleration [1/s^2]"},
           {"u_max", 60.0, "limit of the commanded arm acceleration [rad/s^2]"},
           {"kick_rate", 1.0,
            "near hanging rest |betadot cos beta| is raised to at least kick_rate [rad/s] ..."},
           {"kick_energy", 0.01, "... while E + 2d < kick_energy [J]"},
           {"catch_angle", 0.4, "catch when |beta| < catch_angle [rad] ..."},
           {"catch_energy", 0.3, "... and |E| < catch_energy [J]"},
           {"release_angle", 1.5, "back to the swing when |beta| > release_angle [rad]"},
           {"q", std::vector<double>{0.1, 0, 30, 0},
            "LQR state weights on [alpha, alphadot, beta, betadot]"},
           {"r", 1.0, "LQR input weight"},
           {"amplitude", 0.5,
            "track/mixed: amplitude A of alpha_ref = alpha_c + A sin(2 pi f t) [rad]"},
           {"frequency", 0.2, "track/mixed: frequency f of the arm reference [Hz], 0 .. 5"},
           {"track_delay_s", 3.0, "track/mixed: tracking starts once caught this long [s]"},
           {"feedforward", true,
            "track/mixed: add the linearised model's steady response to the reference "
            "(beta_ref and T_ff, see the header)"},
           {"levels", 5.0,
            "mlprs/mixed: number n >= 2 of torque levels, evenly spaced in "
            "[-level_max, level_max]"},
           {"level_max", 0.1,
            "mlprs/mixed: largest level [N m], <= the env's T_max (default min(0.1, T_max))"},
           {"hold_min", 5.0, "mlprs/mixed: shortest hold [control steps], >= 1"},
           {"hold_max", 25.0, "mlprs/mixed: longest hold [control steps], >= hold_min"},
           {"guard_angle", 1.5,
            "mlprs/mixed: only levels that push the arm back while its stopping angle exceeds "
            "this [rad], 0 .. 3"},
           {"mlprs_s", 50.0, "mixed: seconds of mlprs excitation before the swing-up"}}};
}

namespace {

// An integer option in [lo, hi]; the error names the option and the range.
int GetCount(const OptionReader& reader, const std::string& name, int lo, int hi,
             const std::string& what) {
  const double x = reader.GetNumber(name);
  if (!(x >= lo && x <= hi) || x != std::floor(x)) {
    throw InvalidArgument("teacher furuta-energy-lqr option '" + name + "' (" + what +
                          ") must be a whole number in [" + std::to_string(lo) + ", " +
                          std::to_string(hi) + "], got " + FormatOptionValue(x));
  }
  return static_cast<int>(x);
}

FurutaTeacherMode ParseMode(const std::string& mode) {
  if (mode == "track") return FurutaTeacherMode::kTrack;
  if (mode == "mlprs") return FurutaTeacherMode::kMlprs;
  if (mode == "mixed") return FurutaTeacherMode::kMixed;
  return FurutaTeacherMode::kSwing;
}

}  // namespace

std::unique_ptr<Controller> MakeFurutaEnergyLqr(const Env& env, const Options& options) {
  static const TeacherSpec spec = FurutaEnergyLqrSpec();
  const auto* furuta = dynamic_cast<const FurutaEnv*>(&env);
  if (furuta == nullptr) throw InvalidArgument("furuta-energy-lqr needs the FurutaSwingUp-v0 env");
  OptionReader reader("teacher furuta-energy-lqr", spec.options, options);
  FurutaEnergyLqrConstants k;
  // swing and catch
  k.k_e = reader.GetNumberIn("k_E", 0, 1e9);
  k.e_ref = reader.GetNumberIn("E_ref", -1e3, 1e3);
  k.k_v = reader.GetNumberIn("k_v", 0, 1e6);
  k.k_p = reader.GetNumberIn("k_p", 0, 1e6);
  k.t_max = furuta->torque_limit();
  k.u_max = reader.GetNumberIn("u_max", 0, 1e9);
  k.kick_rate = reader.GetNumberIn("kick_rate", 0, 1e3);
  k.kick_energy = reader.GetNumberIn("kick_energy", 0, 1e3);
  k.catch_angle = reader.GetNumberIn("catch_angle", 0, M_PI);
  k.catch_energy = reader.GetNumberIn("catch_energy", 0, 1e3);
  k.release_angle = reader.GetNumberIn("release_angle", 0, M_PI);
  if (k.release_angle < k.catch_angle) {
    throw InvalidArgument(
        "teacher furuta-energy-lqr option 'release_angle' must be >= 'catch_angle'");
  }
  const std::vector<double> q = reader.GetList("q");
  if (q.size() != 4 || q[0] < 0 || q[1] < 0 || q[2] < 0 || q[3] < 0) {
    throw InvalidArgument(
        "teacher furuta-energy-lqr option 'q' needs 4 non-negative weights on "
        "[alpha, alphadot, beta, betadot]");
  }
  const double r = reader.GetNumberIn("r", 1e-12, 1e12);

  // modes
  k.mode = ParseMode(reader.GetChoice("mode", {"swing", "track", "mlprs", "mixed"}));
  k.dt = env.spec().dt;
  k.amplitude = reader.GetNumberIn("amplitude", 0, M_PI);
  k.frequency = reader.GetNumberIn("frequency", 0, 5);
  k.track_delay_s = reader.GetNumberIn("track_delay_s", 0, 1e6);
  k.feedforward = reader.GetFlag("feedforward");
  k.levels = GetCount(reader, "levels", 2, 1000, "number of torque levels");
  k.level_max = reader.IsSet("level_max") ? reader.GetNumber("level_max")
                                          : std::min(reader.GetNumber("level_max"), k.t_max);
  if (!(k.level_max > 0 && k.level_max <= k.t_max)) {
    throw InvalidArgument(
        "teacher furuta-energy-lqr option 'level_max' must lie in (0, T_max] = (0, " +
        FormatOptionValue(k.t_max) + "] N m, the env's torque limit, got " +
        FormatOptionValue(k.level_max) + "; lower level_max or raise the env's T_max");
  }
  k.hold_min = GetCount(reader, "hold_min", 1, 1000000, "shortest hold in control steps");
  k.hold_max = GetCount(reader, "hold_max", 1, 1000000, "longest hold in control steps");
  if (k.hold_min > k.hold_max) {
    throw InvalidArgument("teacher furuta-energy-lqr option 'hold_min' (" +
                          std::to_string(k.hold_min) + ") must be <= 'hold_max' (" +
                          std::to_string(k.hold_max) + "); lower hold_min or raise hold_max");
  }
  k.guard_angle = reader.GetNumberIn("guard_angle", 0, 3);
  k.mlprs_s = reader.GetNumberIn("mlprs_s", 0, 1e6);

  const Eigen::RowVector4d gain =
      FurutaLqrGain(furuta->params(), Eigen::Vector4d(q[0], q[1], q[2], q[3]), r);
  return std::make_unique<FurutaEnergyLqr>(furuta->params(), k, gain);
}

}  // namespace demogym
