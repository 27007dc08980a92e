// Keeps one fuzz input fast (docs/design.md §11): bounds the work a request
// asks of the server without hiding the paths it takes. Invalid values are
// left as they are (the server rejects them at once); only valid but costly
// ones are brought down:
//  - physics_dt: at most kMaxSubsteps Bullet steps per control step
//    (physics_dt >= dt / kMaxSubsteps);
//  - Demonstrate/Evaluate: episodes x steps x substeps <= kMaxBatchSubsteps,
//    by shortening duration_s (Evaluate's 0, the env's whole episode, too).
// A long episode is fine when its steps are cheap: 0.5 s of cart-pole at
// 10 substeps is 500 substeps, 20 s at one substep 2000.
#ifndef DEMOGYM_TESTS_FUZZ_TAME_H_
#define DEMOGYM_TESTS_FUZZ_TAME_H_

#include <string>

#include "proto/demogym.pb.h"

namespace demogym {
namespace fuzz {

constexpr int kMaxSubsteps = 32;
constexpr double kMaxBatchSubsteps = 10000;

// Physics substeps per control step that env `env_id` runs with `options`
// after TameOptions (1 for an unknown env or an invalid physics_dt).
int SubstepsOf(const std::string& env_id,
               const google::protobuf::Map<std::string, v1::OptionValue>& options);

// Bounds `request` as above; true if it was changed.
bool Tame(v1::Request* request, int max_episodes);

}  // namespace fuzz
}  // namespace demogym

#endif  // DEMOGYM_TESTS_FUZZ_TAME_H_
