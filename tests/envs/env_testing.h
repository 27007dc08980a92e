// Small helpers shared by the env and teacher tests: expecting a demogym
// Error of a given code whose message names what went wrong.
#ifndef DEMOGYM_TESTS_ENVS_ENV_TESTING_H_
#define DEMOGYM_TESTS_ENVS_ENV_TESTING_H_

#include <gtest/gtest.h>

#include <string>
#include <utility>

#include "core/options.h"
#include "core/status.h"
#include "envs/common/registry.h"

namespace demogym {

// Calls `f` and expects it to throw an Error with `code` whose message
// contains `fragment` (any message when `fragment` is empty).
template <typename F>
void ExpectError(F&& f, ErrorCode code, const std::string& fragment = "") {
  try {
    std::forward<F>(f)();
    ADD_FAILURE() << "no error; expected one containing '" << fragment << "'";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), code) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

// Expects BuiltinEnvs().Make(env_id, options) to fail with InvalidArgument
// naming `fragment`.
inline void ExpectInvalidOptions(const std::string& env_id, const Options& options,
                                 const std::string& fragment) {
  SCOPED_TRACE(fragment);
  ExpectError([&] { BuiltinEnvs().Make(env_id, options); }, ErrorCode::kInvalidArgument, fragment);
}

}  // namespace demogym

#endif  // DEMOGYM_TESTS_ENVS_ENV_TESTING_H_
