// RemoteVectorEnv's slices and RemoteEnvPool (clients/cpp/client.h,
// docs/design.md §2.5.1). A vector env of batch_size M < num_envs N is N / M
// server handles of M envs; a step sends one Step per slice through
// Client::Send (clients/cpp/in_flight.cc) and decodes each reply, in the
// order they come, into the rows of its envs. Where the work changes hands:
// this thread packs the actions and hands the bytes to the DEALER (ZeroMQ's
// I/O thread writes them); the server's front end reads each slice's Step
// as it arrives and dispatches it to its workers (§2.9), and the replies
// come back the same way. Once the buffers have their sizes (the third step)
// a step allocates nothing here: each slice reuses its request, its bytes
// and its Info vectors, and the results are buffers of the env.
#include <algorithm>
#include <cstdint>
#include <exception>
#include <limits>
#include <string>
#include <utility>

#include "clients/cpp/client.h"
#include "clients/cpp/step_reply_reader.h"
#include "proto/message_conversion.h"

namespace demogym {
namespace {

// Destructors close their handles with at most this timeout each, one try.
constexpr double kDestructorCloseTimeoutS = 1.0;

std::string SliceName(int k, int begin, int count) {
  return "slice " + std::to_string(k) + " (envs " + std::to_string(begin) + ".." +
         std::to_string(begin + count - 1) + ")";
}

// The seeds of the slices are sums formed here, so the server's rule that a
// run of seeds does not pass 2^64 - 1 (docs/design.md §2.4) is checked
// before they are formed.
void CheckSeedRun(uint64_t seed, int count, const std::string& field) {
  const uint64_t largest = std::numeric_limits<uint64_t>::max() - static_cast<uint64_t>(count - 1);
  if (seed > largest) {
    throw InvalidArgument(field + " " + std::to_string(seed) + " would give env " +
                          std::to_string(count - 1) + " a seed past 2^64 - 1; the largest " +
                          field + " for " + std::to_string(count) + " envs is " +
                          std::to_string(largest));
  }
}

// Gives the state and applied_action vectors of `infos` (the results of
// the steps before) to `spares`, in the order ReadBatchBody takes them
// (clients/cpp/step_reply_reader.h): from the back, env 0's state, applied action,
// then env 1's, ...
void RecycleInfos(std::vector<StepInfo>* infos, std::vector<Eigen::VectorXd>* spares) {
  spares->clear();
  for (auto it = infos->rbegin(); it != infos->rend(); ++it) {
    spares->push_back(std::move(it->applied_action));
    spares->push_back(std::move(it->state));
  }
}

}  // namespace

struct RemoteVectorEnv::Slice {
  uint64_t handle = 0;
  int begin = 0;  // its envs [begin, begin + count)
  int count = 0;
  bool open = false;
  bool resetting = false;  // its call in flight is a Reset (else a Step)
  v1::Request step;        // its Step request (the actions' memory reused)
  PendingCall call;
  std::vector<StepInfo> infos;          // read from its replies, swapped into the results
  std::vector<Eigen::VectorXd> spares;  // the results' Info vectors, reused
};

RemoteVectorEnv::RemoteVectorEnv(Client* client, const std::string& env_id, int num_envs,
                                 const Options& options, uint64_t seed, int batch_size)
    : client_(client) {
  if (num_envs < 1) {
    throw InvalidArgument("num_envs must be >= 1, got " + std::to_string(num_envs));
  }
  batch_size_ = batch_size == 0 ? num_envs : batch_size;
  if (batch_size_ < 1 || batch_size_ > num_envs || num_envs % batch_size_ != 0) {
    throw InvalidArgument("batch_size " + std::to_string(batch_size) + " must divide num_envs " +
                          std::to_string(num_envs) +
                          " (the envs are stepped in slices of batch_size envs; 0 or num_envs "
                          "for one handle)");
  }
  if (batch_size_ == 1 && num_envs > 1) {
    throw InvalidArgument(
        "batch_size 1 would make one-env server handles, which do not autoreset; use "
        "batch_size >= 2 (a divisor of num_envs " +
        std::to_string(num_envs) + ")");
  }
  if (batch_size_ == num_envs) {
    MadeHandle made = client_->Make(env_id, options, num_envs, seed);
    spec_ = std::move(made.spec);
    handle_ = made.handle;
    num_envs_ = made.num_envs;
    batch_size_ = num_envs_;
    auto slice = std::make_unique<Slice>();
    slice->handle = handle_;
    slice->count = num_envs_;
    slice->open = true;
    slices_.push_back(std::move(slice));
  } else {
    num_envs_ = num_envs;
    MakeSlices(env_id, options, seed);
  }
  open_ = true;
  for (auto& slice : slices_) calls_.push_back(&slice->call);
  gathered_.obs.resize(num_envs_, obs_dim());
  gathered_.rewards.resize(num_envs_);
  gathered_.terminated.resize(num_envs_);
  gathered_.truncated.resize(num_envs_);
  gathered_.infos.resize(num_envs_);
}

void RemoteVectorEnv::MakeSlices(const std::string& env_id, const Options& options, uint64_t seed) {
  // slice k: envs [k·M, (k+1)·M) with the seed streams of seed + k·M + j
  CheckSeedRun(seed, num_envs_, "seed");
  try {
    for (int begin = 0; begin < num_envs_; begin += batch_size_) {
      MadeHandle made = client_->Make(env_id, options, batch_size_, seed + begin);
      auto slice = std::make_unique<Slice>();
      slice->handle = made.handle;
      slice->begin = begin;
      slice->count = batch_size_;
      slice->open = true;
      if (slices_.empty()) {
        spec_ = std::move(made.spec);
        handle_ = made.handle;
      }
      slices_.push_back(std::move(slice));
    }
  } catch (...) {
    for (auto& slice : slices_) {
      try {
        client_->CloseHandle(slice->handle);
      } catch (...) {
      }
    }
    slices_.clear();
    throw;
  }
}

RemoteVectorEnv::~RemoteVectorEnv() {
  for (auto& slice : slices_) client_->Abandon(&slice->call);
  if (!open_ || !broken_.empty()) return;  // a server that is gone expires them itself
  for (auto& slice : slices_) {
    try {
      client_->CloseHandle(slice->handle, std::min(kDestructorCloseTimeoutS, client_->timeout_s()),
                           1);
    } catch (...) {
    }
  }
}

void RemoteVectorEnv::Close() {
  if (!open_) return;
  open_ = false;
  // replies still to come are dropped; the server answers a Close after them
  for (auto& slice : slices_) client_->Abandon(&slice->call);
  slices_in_flight_ = 0;
  stepping_ = false;
  for (auto& slice : slices_) {
    if (!slice->open) continue;
    slice->open = false;
    client_->CloseHandle(slice->handle);
  }
}

void RemoteVectorEnv::ThrowBroken() const {
  throw FailedPrecondition("this vector env cannot be used any more: " + broken_ +
                           "; make a new one");
}

RemoteVectorEnv::ResetResult RemoteVectorEnv::ResetSlices(
    const std::vector<uint64_t>& seeds, const std::vector<Eigen::VectorXd>& initial_states) {
  if (slices_in_flight_ > 0) {
    throw FailedPrecondition(
        "Reset while a step is in flight; wait for its result first (StepWait, or Recv "
        "for every slice sent)");
  }
  const int n = num_envs_;
  const auto count_ok = [n](std::size_t size) {
    return size == 0 || size == 1 || size == static_cast<std::size_t>(n);
  };
  if (!count_ok(seeds.size())) {
    throw InvalidArgument("Reset takes no seed, one (env i gets seed + i) or num_envs = " +
                          std::to_string(n) + " seeds, got " + std::to_string(seeds.size()));
  }
  if (!count_ok(initial_states.size())) {
    throw InvalidArgument("Reset takes no initial state, one for all envs or num_envs = " +
                          std::to_string(n) + ", got " + std::to_string(initial_states.size()));
  }
  if (seeds.size() == 1) CheckSeedRun(seeds[0], n, "Reset seed");
  // every slice's Reset in flight, then the replies in any order
  for (auto& slice_ptr : slices_) {
    Slice& slice = *slice_ptr;
    v1::Request request;
    v1::Reset* reset = request.mutable_reset();
    reset->set_handle(slice.handle);
    if (seeds.size() == 1) reset->add_seeds(seeds[0] + slice.begin);
    for (std::size_t i = 0; seeds.size() > 1 && i < static_cast<std::size_t>(slice.count); ++i) {
      reset->add_seeds(seeds[slice.begin + i]);
    }
    for (int i = 0; i < (initial_states.size() > 1 ? slice.count : 1); ++i) {
      if (initial_states.empty()) break;
      const Eigen::VectorXd& state =
          initial_states[initial_states.size() > 1 ? slice.begin + i : 0];
      auto* values = reset->add_initial_states()->mutable_values();
      for (Eigen::Index j = 0; j < state.size(); ++j) values->Add(state[j]);
    }
    slice.resetting = true;
    client_->Send(&request, &slice.call);
    ++slices_in_flight_;
  }
  std::exception_ptr first_error;
  while (slices_in_flight_ > 0) {
    std::exception_ptr error;
    ReceiveSlice(&gathered_, kAtSliceRows, &error);
    if (error != nullptr && first_error == nullptr) first_error = error;
  }
  if (first_error != nullptr) std::rethrow_exception(first_error);
  ResetResult out;
  out.obs = gathered_.obs;
  out.infos = gathered_.infos;
  return out;
}

void RemoteVectorEnv::SendSlice(int k, const Eigen::Ref<const Eigen::MatrixXd>& actions,
                                const int* rows) {
  Slice& slice = *slices_[k];
  v1::Step* step = slice.step.mutable_step();
  step->set_handle(slice.handle);
  google::protobuf::RepeatedField<double>* packed = step->mutable_actions();
  packed->Clear();
  packed->Reserve(slice.count * act_dim());
  for (int i = slice.begin; i < slice.begin + slice.count; ++i) {
    const int row = rows == nullptr ? i : rows[i];
    for (Eigen::Index c = 0; c < actions.cols(); ++c) packed->AddAlreadyReserved(actions(row, c));
  }
  slice.resetting = false;
  client_->Send(&slice.step, &slice.call);
  ++slices_in_flight_;
}

void RemoteVectorEnv::StepAsync(const Eigen::Ref<const Eigen::MatrixXd>& actions) {
  if (!broken_.empty()) ThrowBroken();
  if (actions.rows() != num_envs_ || actions.cols() != act_dim()) {
    throw InvalidArgument("actions is " + std::to_string(actions.rows()) + " x " +
                          std::to_string(actions.cols()) + ", expected num_envs x act_dim = " +
                          std::to_string(num_envs_) + " x " + std::to_string(act_dim()));
  }
  if (slices_in_flight_ > 0) {
    throw FailedPrecondition(
        "a step is already in flight; call StepWait for its result before the next StepAsync");
  }
  for (int k = 0; k < num_slices(); ++k) SendSlice(k, actions, nullptr);
  stepping_ = true;
}

const RemoteVectorEnv::StepResult& RemoteVectorEnv::StepWait() {
  if (!broken_.empty()) ThrowBroken();
  if (!stepping_) {
    throw FailedPrecondition("StepWait without a step in flight; call StepAsync(actions) first");
  }
  std::exception_ptr first_error;
  while (slices_in_flight_ > 0) {
    std::exception_ptr error;
    ReceiveSlice(&gathered_, kAtSliceRows, &error);
    if (error != nullptr && first_error == nullptr) first_error = error;
  }
  stepping_ = false;
  if (first_error != nullptr) std::rethrow_exception(first_error);
  return gathered_;
}

int RemoteVectorEnv::ReceiveSlice(StepResult* out, int first_row, std::exception_ptr* error) {
  WireReply wire;
  AsyncReply got;
  try {
    got = client_->ReceiveAny(calls_.data(), static_cast<int>(calls_.size()), &wire, &step_reply_);
  } catch (const TimeoutError& e) {
    // the server is gone: the env is unusable, its calls forgotten
    broken_ = e.what();
    for (auto& slice : slices_) client_->Abandon(&slice->call);
    slices_in_flight_ = 0;
    stepping_ = false;
    throw;
  }
  --slices_in_flight_;
  Slice& slice = *slices_[got.index];
  const int row0 = first_row == kAtSliceRows ? slice.begin : first_row;
  const bool step = !slice.resetting;
  const v1::Reply::BodyCase body = step ? v1::Reply::kStep : v1::Reply::kReset;
  try {
    RecycleInfos(&slice.infos, &slice.spares);
    BatchArrays arrays;
    bool read = !got.parsed && wire.body == body &&
                ReadBatchBody(wire, &arrays, &slice.infos, &slice.spares);
    if (!read) {
      // the Protobuf path: an error, or bytes laid out otherwise
      if (!got.parsed && !step_reply_.ParseFromArray(got.data, static_cast<int>(got.size))) {
        throw Internal("malformed reply from " + client_->endpoint());
      }
      if (step_reply_.has_error() && step_reply_.error().code() != v1::Error::OK) {
        throw Error(
            ErrorCodeFromWire(step_reply_.error().code()),
            SliceName(got.index, slice.begin, slice.count) + ": " + step_reply_.error().message());
      }
      ExpectBody(step_reply_, body, step ? "Step" : "Reset");
      arrays = step ? ArraysOf(step_reply_.step()) : ArraysOf(step_reply_.reset());
      slice.infos.clear();
      const auto& infos = step ? step_reply_.step().infos() : step_reply_.reset().infos();
      for (const v1::Info& info : infos) slice.infos.push_back(InfoFromWire(info));
    }
    const int m = slice.count;
    const int dim = obs_dim();
    if (arrays.num_obs != m * dim ||
        (step &&
         (arrays.num_rewards != m || arrays.num_terminated != m || arrays.num_truncated != m))) {
      throw Internal("the server sent a " + std::string(step ? "Step" : "Reset") + " reply of " +
                     std::to_string(arrays.num_obs) + " observation values for " +
                     SliceName(got.index, slice.begin, m) + ", expected " + std::to_string(m) +
                     " x " + std::to_string(dim));
    }
    for (int r = 0; r < m; ++r) {
      for (int c = 0; c < dim; ++c)
        out->obs(row0 + r, c) = DoubleAt(arrays.obs + 8 * (r * dim + c));
    }
    if (step) {
      for (int r = 0; r < m; ++r) {
        out->rewards[row0 + r] = DoubleAt(arrays.rewards + 8 * r);
        out->terminated[row0 + r] = arrays.terminated[r] != 0;
        out->truncated[row0 + r] = arrays.truncated[r] != 0;
      }
    }
    slice.infos.resize(m);  // older servers may omit infos
    for (int r = 0; r < m; ++r) std::swap(slice.infos[r], out->infos[row0 + r]);
  } catch (const Error&) {
    *error = std::current_exception();
  }
  return got.index;
}

// ---------------------------------------------------------- RemoteEnvPool

RemoteEnvPool::RemoteEnvPool(Client* client, const std::string& env_id, int num_envs,
                             int batch_size, const Options& options, uint64_t seed)
    : envs_(client, env_id, num_envs, options, seed, batch_size) {
  const int m = envs_.batch_size();
  received_.obs.resize(m, envs_.obs_dim());
  received_.rewards.resize(m);
  received_.terminated.resize(m);
  received_.truncated.resize(m);
  received_.infos.resize(m);
  received_.env_ids.resize(m);
  rows_.assign(envs_.num_envs(), -1);
}

RemoteVectorEnv::ResetResult RemoteEnvPool::Reset(
    const std::vector<uint64_t>& seeds, const std::vector<Eigen::VectorXd>& initial_states) {
  return envs_.Reset(seeds, initial_states);
}

void RemoteEnvPool::Send(const Eigen::Ref<const Eigen::MatrixXd>& actions,
                         const std::vector<int>& env_ids) {
  if (!envs_.broken_.empty()) envs_.ThrowBroken();
  const int n = envs_.num_envs();
  const int m = envs_.batch_size();
  if (actions.rows() != static_cast<Eigen::Index>(env_ids.size()) ||
      actions.cols() != envs_.act_dim()) {
    throw InvalidArgument("actions is " + std::to_string(actions.rows()) + " x " +
                          std::to_string(actions.cols()) + " for " +
                          std::to_string(env_ids.size()) + " env ids; send one row of act_dim = " +
                          std::to_string(envs_.act_dim()) + " values per env id");
  }
  // the row of each env, then whole slices not in flight, before any is sent
  std::fill(rows_.begin(), rows_.end(), -1);
  for (std::size_t j = 0; j < env_ids.size(); ++j) {
    const int id = env_ids[j];
    if (id < 0 || id >= n) {
      throw InvalidArgument("env id " + std::to_string(id) + " is out of range: the pool has " +
                            std::to_string(n) + " envs (ids 0.." + std::to_string(n - 1) + ")");
    }
    if (rows_[id] >= 0) {
      throw InvalidArgument("env id " + std::to_string(id) + " appears twice in env_ids");
    }
    rows_[id] = static_cast<int>(j);
  }
  for (int k = 0; k < envs_.num_slices(); ++k) {
    const int begin = k * m;
    const int given = static_cast<int>(std::count_if(
        rows_.begin() + begin, rows_.begin() + begin + m, [](int row) { return row >= 0; }));
    if (given == 0) continue;
    if (given < m) {
      throw InvalidArgument("env_ids must cover whole slices of batch_size = " + std::to_string(m) +
                            " envs: " + SliceName(k, begin, m) + " has " + std::to_string(given) +
                            " of its envs in env_ids; send all of a " + "slice's envs or none");
    }
    if (envs_.slices_[k]->call.in_flight()) {
      throw FailedPrecondition(SliceName(k, begin, m) +
                               " already has a Step in flight; Recv its result before sending "
                               "it again");
    }
  }
  for (int k = 0; k < envs_.num_slices(); ++k) {
    if (rows_[k * m] >= 0) envs_.SendSlice(k, actions, rows_.data());
  }
}

const RemoteEnvPool::Batch& RemoteEnvPool::Recv() {
  if (!envs_.broken_.empty()) envs_.ThrowBroken();
  if (envs_.slices_in_flight_ == 0) {
    throw FailedPrecondition("Recv without a Step in flight; call Send(actions, env_ids) first");
  }
  std::exception_ptr error;
  const int k = envs_.ReceiveSlice(&received_, 0, &error);
  if (error != nullptr) std::rethrow_exception(error);
  const int begin = envs_.slices_[k]->begin;
  for (int j = 0; j < envs_.batch_size(); ++j) received_.env_ids[j] = begin + j;
  return received_;
}

}  // namespace demogym
