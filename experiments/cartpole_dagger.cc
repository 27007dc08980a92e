// DAgger on seed 001's teacher 2 (energy-lqr on
// CartPoleSwingUpHome-v0), where behavioural cloning fails (cartpole-t2-*:
// the demonstrations never leave the neighbourhood the teacher holds the
// pole in, so the nets learn almost no balancing gain;
// docs/investigations/cartpole-t2-rand10.md). Round 0: 2 fixed-start
// demonstrations of 50 s at the seed's teacher-2 noise (0.1 deg sensor,
// 0.05 N^2 actuator held 1 s), as cartpole-t2-fixed5; rounds 1..7: 5
// random-start episodes of 10 s with the pupil in the loop, beta linear to 0
// over 3 rounds; one tansig layer of 5 (the seed's); targets the teacher's
// labels. Choices (docs/decisions.md "DAgger"): theta observed
// wrapped to (-pi, pi] (angle_wrap=pi: with [0, 2 pi) the upright sits at
// both ends, a jump 5 units cannot draw; sin/cos theta measured worse),
// each round's candidates are the warm start from the previous round's
// weights (100 epochs) and 2 fresh starts (300 epochs), the best on the
// validation protocol kept, and the kept round is the best there too; 10 s
// episodes (5,000 labels a round) instead of 20 s, so that more rounds fit
// below rand10's 45,000 labels.
#include <string>

#include "experiments/builtin_experiments.h"
#include "experiments/dagger.h"

namespace demogym {

Experiment CartPoleT2Dagger() {
  DaggerSpec s;  // fixed starts, 5 episodes a round, linear:3, teacher labels, 300 epochs,
                 // best of 3 in round 0: DaggerSpec's defaults
  s.env_id = "CartPoleSwingUpHome-v0";
  s.teacher = "energy-lqr";
  s.env_options = {{"sensor_noise_deg", 0.1},
                   {"actuator_noise_power", 0.05},
                   {"actuator_noise_hold_s", 1.0},
                   {"angle_wrap", std::string("pi")}};
  s.init_episodes = 2;
  s.init_duration_s = 50;
  s.rounds = 7;
  s.duration_s = 10;
  s.hidden = {5};
  s.round_epochs = 100;
  s.round_restarts = 3;
  return DaggerExperiment("cartpole-t2-dagger", "source 001 teacher 2, by DAgger", "",
                          "grid36 median >= 35/36, min >= 32/36 over seeds 0-4", s);
}

}  // namespace demogym
