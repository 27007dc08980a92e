// DAgger on furuta-energy-lqr from furuta-bc's setting
// (experiments/furuta_bc.cc: 1 deg sensor noise, an actuator disturbance of
// power 4e-4 N^2 m^2 held 1 s, inputs alpha, alpha_dot, sin/cos beta,
// beta_dot, one tansig layer of 10, the teacher's labels). Round 0: 2
// fixed-start demonstrations of 15 s; rounds 1..6: 5 random-start episodes
// of 15 s with the pupil in the loop, beta linear to 0 over 3 rounds; the
// candidates of a round are the warm start (100 epochs) and 2 fresh starts
// (300 epochs), the best on validation kept; the round kept by validation.
#include "experiments/builtin_experiments.h"
#include "experiments/dagger.h"

namespace demogym {

Experiment FurutaDagger() {
  DaggerSpec s;  // fixed starts, 5 episodes a round, linear:3, teacher labels, 300 epochs,
                 // best of 3 in round 0: DaggerSpec's defaults
  s.env_id = "FurutaSwingUp-v0";
  s.teacher = "furuta-energy-lqr";
  s.env_options = {
      {"sensor_noise_deg", 1.0}, {"actuator_noise_power", 4e-4}, {"actuator_noise_hold_s", 1.0}};
  s.init_episodes = 2;
  s.init_duration_s = 15;
  s.rounds = 6;
  s.duration_s = 15;
  s.hidden = {10};
  s.inputs = {"alpha", "alpha_dot", "sin(beta)", "cos(beta)", "beta_dot"};
  s.round_epochs = 100;
  s.round_restarts = 3;
  return DaggerExperiment("furuta-dagger", "DAgger in furuta-bc's setting", "",
                          "grid36 >= 35/36 on every seed 0-4", s);
}

}  // namespace demogym
