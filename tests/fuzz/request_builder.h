// The structure-aware half of fuzz_dispatch (docs/design.md §11): builds
// requests field by field from the fuzzer's bytes, with the registries'
// env ids, teacher ids and option names (and values near their defaults)
// as the vocabulary, so that one input of a few dozen bytes reaches every
// env option of every env, every teacher option of every teacher,
// Demonstrate/Evaluate with odd policies, and handle sequences (Make, then
// Reset/Step/Close on the handle it returned).
#ifndef DEMOGYM_TESTS_FUZZ_REQUEST_BUILDER_H_
#define DEMOGYM_TESTS_FUZZ_REQUEST_BUILDER_H_

#include <fuzzer/FuzzedDataProvider.h>

#include <cstdint>
#include <string>
#include <vector>

#include "proto/demogym.pb.h"

namespace demogym {
namespace fuzz {

// A handle made by an earlier request of the same input.
struct MadeHandle {
  uint64_t id = 0;
  std::string env_id;
  int num_envs = 1;
  int obs_dim = 0;
  int act_dim = 0;
  int state_dim = 0;
  int substeps = 1;
};

// What the requests of one input share.
struct Session {
  std::vector<MadeHandle> handles;
  uint64_t next_request_id = 1;
  uint64_t last_request_id = 0;
};

enum class Kind {
  kPing,
  kListEnvs,
  kMake,
  kReset,
  kStep,
  kClose,
  kDemonstrate,
  kEvaluate,
  kRawFrame,  // bytes as they come: garbage, truncated or hand-made frames
  kStepRun,   // many Steps on one handle: a long episode within the step budget
  kCount
};

// The request kind of the next request (one byte).
Kind ConsumeKind(FuzzedDataProvider* in);

// Fills *request as `kind` from the input; Reset/Step/Close mostly address
// session->handles. Not for kRawFrame or kStepRun.
void BuildRequest(Kind kind, FuzzedDataProvider* in, Session* session, v1::Request* request);

// One Step of `h` with actions of the right size, all equal to one value of
// the input (or a few non-finite ones).
void BuildStep(const MadeHandle& h, FuzzedDataProvider* in, Session* session, v1::Request* request);

}  // namespace fuzz
}  // namespace demogym

#endif  // DEMOGYM_TESTS_FUZZ_REQUEST_BUILDER_H_
