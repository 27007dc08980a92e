#include "teachers/muscle_mlprs.h"

#include <algorithm>
#include <cmath>

#include "core/random.h"
#include "core/status.h"

namespace demogym {
namespace {

class MuscleMlprs : public Controller {
 public:
  MuscleMlprs(int levels, double amplitude, int hold_min, int hold_max)
      : levels_(levels), amplitude_(amplitude), hold_min_(hold_min), hold_max_(hold_max) {}

  void Reset(uint64_t episode_seed) override {
    rng_ = Rng(episode_seed, Stream::kTeacher);
    remaining_ = 0;
    level_ = -1;
  }

  void Act(const Eigen::Ref<const Eigen::VectorXd>& /*obs*/,
           Eigen::Ref<Eigen::VectorXd> action) override {
    // a new level and hold when the last hold is over
    if (remaining_ == 0) {
      // uniform over the levels other than the current one (any at the start)
      const int choices = level_ < 0 ? levels_ : levels_ - 1;
      int j = std::min(choices - 1, static_cast<int>(rng_.Uniform() * choices));
      if (level_ >= 0 && j >= level_) ++j;
      level_ = j;
      value_ = amplitude_ * (-1.0 + 2.0 * j / (levels_ - 1));
      remaining_ =
          hold_min_ + std::min(hold_max_ - hold_min_,
                               static_cast<int>(rng_.Uniform() * (hold_max_ - hold_min_ + 1)));
    }
    --remaining_;
    action[0] = value_;
  }

 private:
  int levels_;
  double amplitude_;
  int hold_min_, hold_max_;
  Rng rng_;
  int remaining_ = 0;
  int level_ = -1;  // index of the level held, -1 before the first draw
  double value_ = 0.0;
};

int WholeNumber(const OptionReader& reader, const std::string& name, double lo, double hi) {
  const double x = reader.GetNumberIn(name, lo, hi);
  if (x != std::floor(x)) {
    throw InvalidArgument("teacher muscle-mlprs option '" + name + "' must be a whole number");
  }
  return static_cast<int>(x);
}

}  // namespace

TeacherSpec MuscleMlprsSpec() {
  return {"muscle-mlprs",
          "multi-level pseudo-random PWM duty held for random whole numbers of periods "
          "(open-loop excitation for identification)",
          "source 003 section 4 (1,000 samples at 0.1 s); docs/design.md §5 (mlprs excitation)",
          {"MuscleArmReach-v0"},
          {{"levels", 7.0, "number of levels evenly spaced in [-amplitude, amplitude], >= 2"},
           {"amplitude", 1.0, "largest |u|, in (0, 1]"},
           {"hold_min", 1.0, "shortest hold [control periods]"},
           {"hold_max", 10.0, "longest hold [control periods]"}}};
}

std::unique_ptr<Controller> MakeMuscleMlprs(const Env& /*env*/, const Options& options) {
  static const TeacherSpec spec = MuscleMlprsSpec();
  OptionReader reader("teacher muscle-mlprs", spec.options, options);
  const int levels = WholeNumber(reader, "levels", 2, 1e6);
  const double amplitude = reader.GetNumberIn("amplitude", 1e-9, 1.0);
  const int hold_min = WholeNumber(reader, "hold_min", 1, 1e6);
  const int hold_max = WholeNumber(reader, "hold_max", 1, 1e6);
  if (hold_max < hold_min) {
    throw InvalidArgument("teacher muscle-mlprs option 'hold_max' must be >= 'hold_min'");
  }
  return std::make_unique<MuscleMlprs>(levels, amplitude, hold_min, hold_max);
}

}  // namespace demogym
