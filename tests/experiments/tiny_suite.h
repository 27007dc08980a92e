// The tiny benchmark suites the benchmark's tests run: one cart-pole task,
// one small budget, short demonstrations, few epochs (tests/experiments).
#ifndef DEMOGYM_TESTS_EXPERIMENTS_TINY_SUITE_H_
#define DEMOGYM_TESTS_EXPERIMENTS_TINY_SUITE_H_

#include <nlohmann/json.hpp>

namespace demogym {

// One task: bangbang-pd from the fixed start, demonstrations of at most 3 s,
// 250 labels, 5 epochs, grid36 only.
inline nlohmann::json TinySuite() {
  return nlohmann::json::parse(R"({
   "format": "demogym-benchmark-suite", "name": "tiny", "version": "0.1",
   "seeds": 2, "seed_stride": 1000, "primary_protocol": "grid36",
   "bootstrap": {"reps": 200, "profile_reps": 50, "seed": 3},
   "quick": {"budget_index": 0, "seeds": 1, "epochs": 3},
   "learners": [
    {"name": "bc", "kind": "bc"},
    {"name": "dart", "kind": "dart", "probe_fraction": 0.5},
    {"name": "dagger", "kind": "dagger", "init_fraction": 0.4, "rounds": 2,
     "round_duration_s": 1, "round_epochs": 3, "validation_episodes": 3},
    {"name": "bc-ensemble", "kind": "bc-ensemble", "members": 3, "member_restarts": 1}],
   "tasks": [
    {"name": "cartpole-swingup", "env_id": "CartPoleSwingUp-v0", "teacher": "bangbang-pd",
     "env_options": {"sensor_noise_deg": 1.0, "actuator_noise_power": 0.1,
                     "actuator_noise_hold_s": 1.0},
     "init": "fixed", "episode_duration_s": 3,
     "train": {"inputs": ["theta", "theta_dot"], "hidden": [3], "target": "applied",
               "goal": 0, "epochs": 5, "restarts": 1},
     "budgets": [250],
     "protocols": ["grid36"]}]})");
}

// TinySuite with two axes of two steps on four random starts.
inline nlohmann::json TinyRobustSuite() {
  nlohmann::json doc = TinySuite();
  doc["tasks"][0]["robustness"] = nlohmann::json::parse(R"({
    "budget_index": 0, "protocol": "random:4,1",
    "axes": [{"name": "pole-length", "option": "pole_length", "values": [0.5, 1.0]},
             {"name": "delay", "option": "action_delay_steps", "values": [0, 3]}]})");
  return doc;
}

}  // namespace demogym

#endif  // DEMOGYM_TESTS_EXPERIMENTS_TINY_SUITE_H_
