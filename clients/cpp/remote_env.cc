// RemoteEnv and RemoteVectorEnv (clients/cpp/client.h). Their Reset and
// Step replies are read straight from the wire bytes (clients/cpp/step_reply_reader.h)
// and by the Protobuf parser when laid out otherwise, with the same result.
#include <algorithm>
#include <cstring>
#include <string>
#include <utility>

#include "clients/cpp/client.h"
#include "clients/cpp/step_reply_reader.h"
#include "proto/message_conversion.h"

namespace demogym {
namespace {

// Destructors close their handle with at most this timeout, so that a
// vanished server delays the exit by little.
constexpr double kDestructorCloseTimeoutS = 1.0;

// A Reset or Step reply of a handle, whichever path read it (a Reset's
// rewards, terminated, truncated stay empty).
using Batch = RemoteVectorEnv::StepResult;

// A destructor's Close of `handle` when `*open`: a short timeout, one try,
// errors ignored (the server may be gone; the handle expires there).
void CloseAtExit(Client* client, uint64_t handle, bool* open) {
  if (!*open) return;
  *open = false;
  try {
    client->CloseHandle(handle, std::min(kDestructorCloseTimeoutS, client->timeout_s()), 1);
  } catch (...) {
  }
}

void PackRow(const Eigen::Ref<const Eigen::VectorXd>& row,
             google::protobuf::RepeatedField<double>* out) {
  for (Eigen::Index i = 0; i < row.size(); ++i) out->Add(row[i]);
}

// Checks the counts of `arrays` (a Step reply's when `step`, else a
// Reset's) against num_envs envs of obs_dim values and copies them into
// `*out`: obs row-major on the wire, the rest one value per env. Throws
// Internal on other counts; `single` words the message for a single env.
void UnpackArrays(const BatchArrays& arrays, bool step, int num_envs, int obs_dim, bool single,
                  Batch* out) {
  if (step && (arrays.num_rewards != num_envs || arrays.num_terminated != num_envs ||
               arrays.num_truncated != num_envs)) {
    throw Internal(
        "the server sent a Step reply for " + std::to_string(arrays.num_rewards) +
        (single ? " envs to a single-env handle" : " envs, expected " + std::to_string(num_envs)));
  }
  if (arrays.num_obs != num_envs * obs_dim) {
    throw Internal("the server sent " + std::to_string(arrays.num_obs) +
                   " observation values, expected " + std::to_string(num_envs) + " x " +
                   std::to_string(obs_dim));
  }
  out->obs.resize(num_envs, obs_dim);
  if (num_envs == 1 || obs_dim == 1) {  // the same layout: one copy
    if (arrays.num_obs > 0) std::memcpy(out->obs.data(), arrays.obs, 8 * arrays.num_obs);
  } else {
    for (int r = 0; r < num_envs; ++r) {
      for (int c = 0; c < obs_dim; ++c)
        out->obs(r, c) = DoubleAt(arrays.obs + 8 * (r * obs_dim + c));
    }
  }
  if (!step) return;
  out->rewards.resize(num_envs);
  if (num_envs > 0) std::memcpy(out->rewards.data(), arrays.rewards, 8 * num_envs);
  out->terminated.resize(num_envs);
  out->truncated.resize(num_envs);
  for (int i = 0; i < num_envs; ++i) {
    out->terminated[i] = arrays.terminated[i] != 0;
    out->truncated[i] = arrays.truncated[i] != 0;
  }
}

void UnpackInfos(const google::protobuf::RepeatedPtrField<v1::Info>& infos,
                 std::vector<StepInfo>* out) {
  out->clear();
  for (const v1::Info& info : infos) out->push_back(InfoFromWire(info));
}

// Makes `*spares` hold, from the back, a state (state_dim) and an
// applied_action (act_dim) vector per env for ReadBatchBody. Allocated
// before the large arrays of a Step (the frame sent, infos, obs), these
// small vectors reuse the memory the caller's last result freed; after
// them, glibc's malloc first consolidates that memory, which made them cost
// twice as much (about 12 us against 6 us per 256-env Step).
void FillSpares(int num_envs, int state_dim, int act_dim, std::vector<Eigen::VectorXd>* spares) {
  spares->resize(2 * num_envs);
  for (int i = 0; i < num_envs; ++i) {
    Eigen::VectorXd& applied = (*spares)[2 * i];
    Eigen::VectorXd& state = (*spares)[2 * i + 1];
    if (applied.size() != act_dim) applied.resize(act_dim);
    if (state.size() != state_dim) state.resize(state_dim);
  }
}

// One Reset or Step round trip (`request`) of a handle of num_envs envs:
// the reply read straight from its bytes into `*out` (its Info arrays
// taken from `*spares` when not null), or parsed into `*reply` and
// unpacked from there. Older or leaner servers may omit infos;
// `out->infos` has one per env regardless.
void CallBatch(Client* client, v1::Request* request, v1::Reply* reply, int num_envs, int obs_dim,
               bool single, Batch* out, std::vector<Eigen::VectorXd>* spares = nullptr) {
  const bool step = request->has_step();
  const v1::Reply::BodyCase body = step ? v1::Reply::kStep : v1::Reply::kReset;
  out->infos.reserve(num_envs);
  const bool decoded =
      client->CallDecoded(request, reply, client->timeout_s(), [&](const WireReply& wire) {
        BatchArrays arrays;
        if (wire.body != body || !ReadBatchBody(wire, &arrays, &out->infos, spares)) return false;
        UnpackArrays(arrays, step, num_envs, obs_dim, single, out);
        return true;
      });
  if (!decoded) {
    ExpectBody(*reply, body, step ? "Step" : "Reset");
    if (step) {
      UnpackArrays(ArraysOf(reply->step()), true, num_envs, obs_dim, single, out);
      UnpackInfos(reply->step().infos(), &out->infos);
    } else {
      UnpackArrays(ArraysOf(reply->reset()), false, num_envs, obs_dim, single, out);
      UnpackInfos(reply->reset().infos(), &out->infos);
    }
  }
  out->infos.resize(num_envs);
}

}  // namespace

// ------------------------------------------------------------- RemoteEnv

RemoteEnv::RemoteEnv(Client* client, const std::string& env_id, const Options& options,
                     uint64_t seed)
    : client_(client) {
  MadeHandle made = client_->Make(env_id, options, 1, seed);
  spec_ = std::move(made.spec);
  handle_ = made.handle;
  open_ = true;
}

RemoteEnv::~RemoteEnv() { CloseAtExit(client_, handle_, &open_); }

RemoteEnv::ResetResult RemoteEnv::Reset(std::optional<uint64_t> seed,
                                        const std::optional<Eigen::VectorXd>& initial_state) {
  // one Reset message for the single env
  v1::Request request;
  v1::Reset* reset = request.mutable_reset();
  reset->set_handle(handle_);
  if (seed.has_value()) reset->add_seeds(*seed);
  if (initial_state.has_value()) {
    PackRow(*initial_state, reset->add_initial_states()->mutable_values());
  }
  Batch batch;
  CallBatch(client_, &request, &step_reply_, 1, obs_dim(), true, &batch);
  ResetResult out;
  out.obs = batch.obs.row(0);
  out.info = std::move(batch.infos[0]);
  return out;
}

RemoteEnv::StepResult RemoteEnv::Step(const Eigen::Ref<const Eigen::VectorXd>& action) {
  // one Step message; the server validates the action
  v1::Step* step = step_request_.mutable_step();
  step->set_handle(handle_);
  step->mutable_actions()->Clear();
  PackRow(action, step->mutable_actions());
  Batch batch;
  CallBatch(client_, &step_request_, &step_reply_, 1, obs_dim(), true, &batch);
  StepResult out;
  out.obs = batch.obs.row(0);
  out.reward = batch.rewards[0];
  out.terminated = batch.terminated[0];
  out.truncated = batch.truncated[0];
  out.info = std::move(batch.infos[0]);
  return out;
}

void RemoteEnv::Close() {
  if (!open_) return;
  open_ = false;
  client_->CloseHandle(handle_);
}

// ------------------------------------------------------- RemoteVectorEnv

RemoteVectorEnv::ResetResult RemoteVectorEnv::Reset(
    const std::vector<uint64_t>& seeds, const std::vector<Eigen::VectorXd>& initial_states) {
  if (!broken_.empty()) ThrowBroken();
  if (slices_.size() > 1 || slices_in_flight_ > 0) return ResetSlices(seeds, initial_states);
  // one Reset message for all envs
  v1::Request request;
  v1::Reset* reset = request.mutable_reset();
  reset->set_handle(handle_);
  for (uint64_t seed : seeds) reset->add_seeds(seed);
  for (const Eigen::VectorXd& state : initial_states) {
    PackRow(state, reset->add_initial_states()->mutable_values());
  }
  Batch batch;
  CallBatch(client_, &request, &step_reply_, num_envs_, obs_dim(), false, &batch);
  ResetResult out;
  out.obs = std::move(batch.obs);
  out.infos = std::move(batch.infos);
  return out;
}

RemoteVectorEnv::StepResult RemoteVectorEnv::Step(
    const Eigen::Ref<const Eigen::MatrixXd>& actions) {
  if (actions.rows() != num_envs_) {
    throw InvalidArgument("actions has " + std::to_string(actions.rows()) +
                          " rows, expected num_envs = " + std::to_string(num_envs_));
  }
  if (!broken_.empty()) ThrowBroken();
  if (slices_.size() > 1 || slices_in_flight_ > 0) {
    StepAsync(actions);  // FailedPrecondition while a step is in flight
    return StepWait();
  }
  // pack row-major (env by env) into one Step message
  v1::Step* step = step_request_.mutable_step();
  step->set_handle(handle_);
  FillSpares(num_envs_, spec_.state_dim, act_dim(), &spares_);
  google::protobuf::RepeatedField<double>* packed = step->mutable_actions();
  packed->Clear();
  packed->Reserve(static_cast<int>(actions.size()));
  for (Eigen::Index r = 0; r < actions.rows(); ++r) {
    for (Eigen::Index c = 0; c < actions.cols(); ++c) {
      packed->AddAlreadyReserved(actions(r, c));
    }
  }
  StepResult out;
  CallBatch(client_, &step_request_, &step_reply_, num_envs_, obs_dim(), false, &out, &spares_);
  return out;
}

}  // namespace demogym
