// flex_tip_floor: what the final-second tip vibration of flex-lqg's reach is
// made of (docs/decisions.md "FlexArm reach: vibration in the settled phase").
// For every grid36 target of FlexArm-v0's task reach it runs the teacher,
// designed for the env's own sensor noise, on plants with that noise, with no
// sensor noise, with the encoder alone and with the accelerometer noise alone,
// and prints the RMS of the true tip accelerations a1, a2 over the final 1 s
// (FinalTipAccelerationRms) per target, then the median over the grid.
//
//   flex_tip_floor [--env-only] [--end-s S] [LABEL=teacher-option,...]...
// each argument one teacher configuration, e.g. `hub=feedback=hub`
// `lqg=` (defaults) `soft=voltage_scale=0.5`; numbers or text values.
// --env-only: the env's noise alone (a quarter of the episodes); --end-s S:
// cut the episodes at S s (default 6), so the RMS is over [S - 1, S] s (the
// success flags then judge that second).
// A measurement tool, not a test: it runs 36 x 4 episodes per configuration.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/status.h"
#include "core/trajectory.h"
#include "envs/common/registry.h"
#include "envs/flexarm.h"
#include "teachers/common/rollout.h"
#include "teachers/common/teacher.h"

namespace demogym {
namespace {

struct Config {
  std::string label;
  Options options;
};

Config ParseConfig(const std::string& arg) {
  Config c;
  const size_t eq = arg.find('=');
  c.label = arg.substr(0, eq);
  std::string rest = eq == std::string::npos ? "" : arg.substr(eq + 1);
  while (!rest.empty()) {
    const size_t comma = rest.find(',');
    const std::string kv = rest.substr(0, comma);
    rest = comma == std::string::npos ? "" : rest.substr(comma + 1);
    const size_t e = kv.find('=');
    if (e == std::string::npos) {
      std::fprintf(stderr, "flex_tip_floor: '%s' is not name=value\n", kv.c_str());
      std::exit(2);
    }
    const std::string name = kv.substr(0, e), value = kv.substr(e + 1);
    char* end = nullptr;
    const double number = std::strtod(value.c_str(), &end);
    if (end != value.c_str() && *end == '\0') {
      c.options[name] = number;
    } else {
      c.options[name] = value;
    }
  }
  return c;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

int Main(int argc, char** argv) {
  std::vector<Config> configs;
  bool env_only = false;
  int end_s = 6;  // the episode is cut at end_s: the RMS is over [end_s - 1, end_s]
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--env-only") {
      env_only = true;
    } else if (std::string(argv[i]) == "--end-s" && i + 1 < argc) {
      end_s = std::atoi(argv[++i]);
    } else {
      configs.push_back(ParseConfig(argv[i]));
    }
  }
  if (configs.empty()) configs = {ParseConfig("lqg="), ParseConfig("hub=feedback=hub")};
  const Options reach = {{"task", std::string("reach")}};
  // the plants: the env's noise, none, encoder alone, accelerometer noise alone
  std::vector<std::pair<std::string, Options>> plants = {
      {"env", {}},
      {"none", {{"encoder_cpr", 0.0}, {"accel_noise_std", 0.0}}},
      {"encoder", {{"accel_noise_std", 0.0}}},
      {"accel", {{"encoder_cpr", 0.0}}}};
  if (env_only) plants.resize(1);
  std::unique_ptr<Env> design_env = BuiltinEnvs().Make("FlexArm-v0", reach);
  const std::vector<Eigen::VectorXd> grid = design_env->ExecutionGrid();
  for (const Config& config : configs) {
    std::unique_ptr<Controller> c = BuiltinTeachers().Make("flex-lqg", *design_env, config.options);
    std::printf("== %s\n", config.label.c_str());
    std::printf("%-8s %-8s", "t1", "t2");
    for (const auto& p : plants) std::printf(" %8s_a1 %8s_a2", p.first.c_str(), p.first.c_str());
    std::printf(" success\n");
    std::vector<std::vector<double>> a2(plants.size()), a1(plants.size());
    int successes = 0;
    double worst_mean = 0, worst_std = 0, worst_rate = 0;  // [deg], [deg], [deg/s] (env plant)
    for (size_t g = 0; g < grid.size(); ++g) {
      const Eigen::VectorXd& start = grid[g];
      const Eigen::Index m = start.size();
      std::printf("%-8.1f %-8.1f", start[m - 2] * 180 / M_PI, start[m - 1] * 180 / M_PI);
      bool env_success = false;
      for (size_t p = 0; p < plants.size(); ++p) {
        Options env_options = plants[p].second;
        env_options["task"] = std::string("reach");
        env_options["max_episode_steps"] = 100.0 * end_s;
        std::unique_ptr<Env> env = BuiltinEnvs().Make("FlexArm-v0", env_options);
        const Trajectory t = RunEpisode(env.get(), c.get(), g, &start);
        const Eigen::Vector2d rms =
            dynamic_cast<const FlexArmEnv*>(env.get())->FinalTipAccelerationRms(100);
        a1[p].push_back(rms[0]);
        a2[p].push_back(rms[1]);
        if (p == 0) {
          env_success = t.success;
          const auto* arm = dynamic_cast<const FlexArmEnv*>(env.get());
          const int n = arm->model().dofs();
          const int hubs[2] = {0, arm->params().theta2_index()};
          for (int k = 0; k < 2; ++k) {
            const Eigen::ArrayXd e =
                (t.states.col(hubs[k]).tail(100).array() - start[m - 2 + k]) * 180 / M_PI;
            const Eigen::ArrayXd rate = t.states.col(n + hubs[k]).tail(100).array() * 180 / M_PI;
            worst_mean = std::max(worst_mean, std::abs(e.mean()));
            worst_std = std::max(worst_std, std::sqrt((e - e.mean()).square().mean()));
            worst_rate = std::max(worst_rate, std::sqrt(rate.square().mean()));
          }
        }
        std::printf(" %11.4f %11.4f", rms[0], rms[1]);
      }
      successes += env_success;
      std::printf(" %d\n", env_success ? 1 : 0);
    }
    std::printf("%-17s", "median");
    for (size_t p = 0; p < plants.size(); ++p)
      std::printf(" %11.4f %11.4f", Median(a1[p]), Median(a2[p]));
    std::printf(" %d/%zu\n", successes, grid.size());
    std::printf(
        "worst over the grid (env noise): |mean e| %.3f deg, std e %.4f deg, RMS rate %.3f deg/s\n",
        worst_mean, worst_std, worst_rate);
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace
}  // namespace demogym

int main(int argc, char** argv) {
  try {
    return demogym::Main(argc, argv);
  } catch (const demogym::Error& e) {
    std::fprintf(stderr, "flex_tip_floor: %s\n", e.what());
    return 2;
  }
}
