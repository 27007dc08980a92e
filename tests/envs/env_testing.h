// Small helpers shared by the env and teacher tests: expecting a demogym
// Error of a given code whose message names what went wrong, and option
// checks.
#ifndef DEMOGYM_TESTS_ENVS_ENV_TESTING_H_
#define DEMOGYM_TESTS_ENVS_ENV_TESTING_H_

#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <variant>
#include <vector>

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

// For every declared option in `specs`, expects `make(options)` with a value
// of another type (a number for a text option, a text otherwise) to fail with
// InvalidArgument "option 'NAME' of OWNER takes a TYPE".
template <typename Make>
void ExpectOptionTypesChecked(const std::vector<OptionSpec>& specs, const std::string& owner,
                              Make make) {
  for (const OptionSpec& o : specs) {
    SCOPED_TRACE(o.name);
    const OptionValue& d = o.default_value;
    const bool text = std::holds_alternative<std::string>(d);
    const std::string type = text                                ? "text"
                             : std::holds_alternative<double>(d) ? "number"
                             : std::holds_alternative<bool>(d)   ? "flag"
                                                                 : "list";
    const Options wrong = {{o.name, text ? OptionValue(1.0) : OptionValue(std::string("heavy"))}};
    ExpectError([&] { make(wrong); }, ErrorCode::kInvalidArgument,
                "option '" + o.name + "' of " + owner + " takes a " + type);
  }
}

}  // namespace demogym

#endif  // DEMOGYM_TESTS_ENVS_ENV_TESTING_H_
