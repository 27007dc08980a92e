// Seed ranges of requests (docs/design.md §2.4): a request that seeds its
// envs or episodes seed, seed + 1, ..., seed + count - 1 must not run past
// 2^64 - 1, where the seeds would wrap to 0, 1, ... and repeat the episodes
// of another seed.
#ifndef DEMOGYM_SERVER_SEEDS_H_
#define DEMOGYM_SERVER_SEEDS_H_

#include <cstdint>
#include <string>

namespace demogym {
namespace server_internal {

// Throws InvalidArgument naming `field` (e.g. "Make.seed") and the largest
// seed allowed unless seed + count - 1 <= 2^64 - 1 (count >= 1; `what`
// says what the count counts, e.g. "envs").
void CheckSeedSpan(const std::string& field, uint64_t seed, uint64_t count,
                   const std::string& what);

}  // namespace server_internal
}  // namespace demogym

#endif  // DEMOGYM_SERVER_SEEDS_H_
