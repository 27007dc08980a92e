#include "teachers/muscle_pid.h"

#include <algorithm>
#include <cmath>

#include "core/status.h"

namespace demogym {
namespace {

class MusclePid : public Controller {
 public:
  MusclePid(double kp, double ki, double kd, bool back_calculation, double tracking_time, double dt)
      : kp_(kp),
        ki_(ki),
        kd_(kd),
        back_calculation_(back_calculation),
        tracking_time_(tracking_time),
        dt_(dt) {}

  void Reset(uint64_t /*episode_seed*/) override { integral_ = 0.0; }

  void Act(const Eigen::Ref<const Eigen::VectorXd>& obs,
           Eigen::Ref<Eigen::VectorXd> action) override {
    // pid on e = theta_ref - theta, derivative on the measured rate
    const double e = obs[4] - obs[0];
    const double v = kp_ * e + integral_ - kd_ * obs[1];
    const double u = std::clamp(v, -1.0, 1.0);
    // anti-windup
    if (back_calculation_) {
      integral_ += (ki_ * e + (u - v) / tracking_time_) * dt_;
    } else if (u == v || (v > 1.0 && e < 0.0) || (v < -1.0 && e > 0.0)) {
      integral_ += ki_ * e * dt_;
    }
    action[0] = u;
  }

 private:
  double kp_, ki_, kd_;
  bool back_calculation_;
  double tracking_time_, dt_;
  double integral_ = 0.0;
};

}  // namespace

TeacherSpec MusclePidSpec() {
  return {"muscle-pid",
          "PID with anti-windup on theta_ref - theta -> PWM duty u in [-1, 1]",
          "docs/design.md §5; source 003 3.5 (PMA with PWM valves)",
          {"MuscleArmReach-v0"},
          {{"kp", 1.0, "proportional gain [1/rad]"},
           {"ki", 0.5, "integral gain [1/(rad s)]"},
           {"kd", 0.5, "derivative gain on the measured rate [s/rad]"},
           {"anti_windup", std::string("clamping"),
            "clamping (conditional integration) | back_calculation"},
           {"tracking_time", 1.0, "back-calculation tracking time constant [s]"}}};
}

std::unique_ptr<Controller> MakeMusclePid(const Env& env, const Options& options) {
  static const TeacherSpec spec = MusclePidSpec();
  OptionReader reader("teacher muscle-pid", spec.options, options);
  const bool back =
      reader.GetChoice("anti_windup", {"clamping", "back_calculation"}) == "back_calculation";
  return std::make_unique<MusclePid>(reader.GetNumberIn("kp", 0, 1e6),
                                     reader.GetNumberIn("ki", 0, 1e6),
                                     reader.GetNumberIn("kd", 0, 1e6), back,
                                     reader.GetNumberIn("tracking_time", 1e-6, 1e6), env.spec().dt);
}

}  // namespace demogym
