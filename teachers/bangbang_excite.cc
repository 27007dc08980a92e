#include "teachers/bangbang_excite.h"

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "core/status.h"
#include "envs/common/env.h"

namespace demogym {
namespace {

// One doublet of one hub: sign·A on [start, start + half), −sign·A on
// [start + half, start + 2·half), in control steps.
struct Doublet {
  long start, half;
  double sign;
};

class BangBangExcite : public Controller {
 public:
  BangBangExcite(std::vector<std::vector<Doublet>> hubs, std::vector<double> amplitudes)
      : hubs_(std::move(hubs)), amplitudes_(std::move(amplitudes)) {}

  void Reset(uint64_t /*episode_seed*/) override { step_ = 0; }

  void Act(const Eigen::Ref<const Eigen::VectorXd>& /*obs*/,
           Eigen::Ref<Eigen::VectorXd> action) override {
    // each hub: the level of the doublet covering this step, else 0
    for (size_t i = 0; i < hubs_.size(); ++i) {
      double u = 0.0;
      for (const Doublet& d : hubs_[i]) {
        if (step_ >= d.start && step_ < d.start + d.half) u = d.sign;
        if (step_ >= d.start + d.half && step_ < d.start + 2 * d.half) u = -d.sign;
      }
      action[static_cast<Eigen::Index>(i)] = u * amplitudes_[i];
    }
    ++step_;
  }

 private:
  std::vector<std::vector<Doublet>> hubs_;
  std::vector<double> amplitudes_;
  long step_ = 0;
};

// Doublets at `starts` [s] with half-width `half` [s] and signs +, −, +, ...
// (`first` the first sign), on the control grid of period dt.
std::vector<Doublet> Doublets(const std::vector<double>& starts, double half, double first,
                              double dt) {
  std::vector<Doublet> out;
  double sign = first;
  for (double s : starts) {
    out.push_back({std::lround(s / dt), std::lround(half / dt), sign});
    sign = -sign;
  }
  return out;
}

}  // namespace

TeacherSpec BangBangExciteSpec() {
  return {"bangbang-excite",
          "bang-bang doublets on both hubs (open-loop excitation for identification; timings "
          "in teachers/bangbang_excite.h)",
          "source 002 §2 (±0.7 V and ±0.5 V bang-bang, 9 s at 0.01 s); docs/design.md §5",
          {"FlexArm-v0"},
          {{"amplitude1", 0.7, "hub 1 level |u1| [V], in (0, 5]"},
           {"amplitude2", 0.5, "hub 2 level |u2| [V], in (0, 5]"},
           {"pattern", std::string("doublets"),
            "doublets (hub 1 at 0.3, 3.0, 6.8 s, hub 2 at 1.5, 4.2, 8.0 s) or single (+A on "
            "[0.5, 1.5) s, -A on [1.5, 2.5) s)"}}};
}

std::unique_ptr<Controller> MakeBangBangExcite(const Env& env, const Options& options) {
  static const TeacherSpec spec = BangBangExciteSpec();
  OptionReader reader("teacher bangbang-excite", spec.options, options);
  const double a1 = reader.GetNumberIn("amplitude1", 1e-9, 5.0);
  const double a2 = reader.GetNumberIn("amplitude2", 1e-9, 5.0);
  const std::string pattern = reader.GetChoice("pattern", {"doublets", "single"});
  const double dt = env.spec().dt;
  if (!(dt > 0.0) || env.act_dim() != 2) {
    throw InvalidArgument("teacher bangbang-excite needs a two-input env with dt > 0");
  }
  std::vector<std::vector<Doublet>> hubs;
  if (pattern == "single") {
    hubs = {Doublets({0.5}, 1.0, 1.0, dt), Doublets({0.5}, 1.0, 1.0, dt)};
  } else {
    hubs = {Doublets({0.3, 3.0, 6.8}, 0.5, 1.0, dt), Doublets({1.5, 4.2, 8.0}, 0.4, 1.0, dt)};
  }
  return std::make_unique<BangBangExcite>(std::move(hubs), std::vector<double>{a1, a2});
}

}  // namespace demogym
