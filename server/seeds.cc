#include "server/seeds.h"

#include <limits>

#include "core/status.h"

namespace demogym {
namespace server_internal {

void CheckSeedSpan(const std::string& field, uint64_t seed, uint64_t count,
                   const std::string& what) {
  if (count == 0) return;
  const uint64_t largest = std::numeric_limits<uint64_t>::max() - (count - 1);
  if (seed <= largest) return;
  throw InvalidArgument(
      field + " = " + std::to_string(seed) + " with " + std::to_string(count) + " " + what +
      " would seed them up to " + std::to_string(seed) + " + " + std::to_string(count - 1) +
      ", past 2^64 - 1 = " + std::to_string(std::numeric_limits<uint64_t>::max()) +
      ", where seeds wrap to 0, 1, ... and repeat the episodes of another "
      "seed; use a seed of at most 2^64 - " +
      std::to_string(count) + " = " + std::to_string(largest));
}

}  // namespace server_internal
}  // namespace demogym
