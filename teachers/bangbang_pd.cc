#include "teachers/bangbang_pd.h"

#include <cmath>

#include "core/angles.h"

namespace demogym {
namespace {

class BangBangPd : public Controller {
 public:
  BangBangPd(double kp, double kd, double swing_force)
      : kp_(kp), kd_(kd), swing_force_(swing_force) {}

  void Act(const Eigen::Ref<const Eigen::VectorXd>& obs,
           Eigen::Ref<Eigen::VectorXd> action) override {
    const double theta_dot = obs[3];
    const double phi = WrapTwoPi(obs[2]);
    const double window = M_PI / 18;
    if (std::abs(phi - window) <= window) {
      action[0] = -kp_ * (0 - phi) - kd_ * (0 - theta_dot);
    } else if (std::abs(phi - 35 * window) <= window) {
      action[0] = -kp_ * (2 * M_PI - phi) - kd_ * (0 - theta_dot);
    } else {
      action[0] = swing_force_ * (theta_dot >= 0 ? 1.0 : -1.0);
    }
  }

 private:
  double kp_, kd_, swing_force_;
};

}  // namespace

TeacherSpec BangBangPdSpec() {
  return {"bangbang-pd",
          "source 001 teacher 1: constant-force swing (1 N in the direction of thetadot) and a PD "
          "catch within 20 deg of upright",
          "source 001 chapter 4.1, appendix A.3",
          {"CartPoleSwingUp-v0"},
          {{"kp", 40.0, "PD proportional gain [N/rad]"},
           {"kd", 10.0, "PD derivative gain [N s/rad]"},
           {"swing_force", 1.0, "swing-up force magnitude [N]"}}};
}

std::unique_ptr<Controller> MakeBangBangPd(const Env& /*env*/, const Options& options) {
  static const TeacherSpec spec = BangBangPdSpec();
  OptionReader reader("teacher bangbang-pd", spec.options, options);
  return std::make_unique<BangBangPd>(reader.GetNumberIn("kp", 0, 1e6),
                                      reader.GetNumberIn("kd", 0, 1e6),
                                      reader.GetNumberIn("swing_force", 0, 1e6));
}

}  // namespace demogym
