#include "server/requests.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <string>
#include <utility>

#include "core/status.h"
#include "proto/message_conversion.h"
#include "server/seeds.h"
#include "server/step_reply_writer.h"

namespace demogym {
namespace server_internal {
namespace {

constexpr char kServerName[] = "demogym-server 0.1.0";
constexpr uint32_t kProtocolVersion = 1;
// A Reset/Step whose handle's previous request took less than this on
// every shard is worth spinning on: its reply comes sooner than a sleeping
// front end is woken on this machine; a longer one is not (meanwhile the
// front end serves other clients; docs/design.md §2.9).
constexpr std::chrono::microseconds kSpinWorthyRun{100};
// A Step whose handle's previous Step took less than this on every shard
// runs its first shard on the front end (the others on their workers
// meanwhile) when nothing else waits: handing a short shard to a worker and
// being woken by its return costs more than running it (measured:
// docs/decisions.md "Short Steps on the front end"). The bound is a
// worker's slice, what a job of another client may wait behind one
// (docs/design.md §2.9); the front end cuts a shard that turns out longer
// after that much and hands its rest to its worker.
constexpr Clock::duration kFrontEndStep = WorkerThread::kSlice;

}  // namespace

void CheckBudgets(const ServerConfig& config) {
  if (config.max_envs_total < 1) throw InvalidArgument("--max-envs-total must be >= 1");
  if (config.max_policy_weights < 1) throw InvalidArgument("--max-policy-weights must be >= 1");
  if (config.max_request_steps < 1) throw InvalidArgument("--max-request-steps must be >= 1");
  if (config.max_step_substeps < 1) throw InvalidArgument("--max-step-substeps must be >= 1");
  if (config.max_reply_bytes_in_flight < 1) {
    throw InvalidArgument("--max-reply-bytes-in-flight must be >= 1");
  }
  if (config.max_cached_reply_bytes < 1) {
    throw InvalidArgument("--max-cached-reply-bytes must be >= 1");
  }
  if (config.max_unread_reply_bytes < 1) {
    throw InvalidArgument("--max-unread-reply-bytes must be >= 1");
  }
  if (config.max_unread_reply_bytes_total < 1) {
    throw InvalidArgument("--max-unread-reply-bytes-total must be >= 1");
  }
  if (config.max_queued_request_bytes < 1) {
    throw InvalidArgument("--max-queued-request-bytes must be >= 1");
  }
}

void Requests::SpecToWire(const EnvSpec& spec, v1::EnvSpec* out) const {
  EnvSpecToWire(spec, out);
  out->clear_teachers();
  for (const std::string& t : teachers_.TeachersFor(spec.id)) out->add_teachers(t);
}

void Requests::Ping(const Op& op) {
  v1::Reply reply;
  reply.set_request_id(op.request.request_id());
  reply.mutable_pong()->set_server(kServerName);
  reply.mutable_pong()->set_protocol_version(kProtocolVersion);
  replier_->Send(op, reply);
}

void Requests::ListEnvs(const Op& op) {
  v1::Reply reply;
  reply.set_request_id(op.request.request_id());
  v1::ListEnvsReply* out = reply.mutable_list_envs();
  for (const EnvSpec& spec : registry_.specs()) SpecToWire(spec, out->add_envs());
  v1::Limits* limits = out->mutable_limits();
  limits->set_max_message_bytes(config_.max_message_bytes);
  limits->set_max_envs_per_client(static_cast<uint32_t>(config_.max_envs_per_client));
  limits->set_max_batch(static_cast<uint32_t>(config_.max_batch));
  limits->set_max_clients(static_cast<uint32_t>(config_.max_clients));
  limits->set_threads(static_cast<uint32_t>(threads()));
  limits->set_idle_expiry_s(config_.idle_expiry_s);
  limits->set_max_episodes(static_cast<uint32_t>(config_.max_episodes));
  limits->set_max_envs_total(static_cast<uint32_t>(config_.max_envs_total));
  limits->set_max_policy_weights(static_cast<uint64_t>(config_.max_policy_weights));
  limits->set_max_request_steps(static_cast<uint64_t>(config_.max_request_steps));
  limits->set_max_reply_bytes_in_flight(config_.max_reply_bytes_in_flight);
  limits->set_max_step_substeps(static_cast<uint64_t>(config_.max_step_substeps));
  limits->set_max_unread_reply_bytes(config_.max_unread_reply_bytes);
  limits->set_max_unread_reply_bytes_total(config_.max_unread_reply_bytes_total);
  limits->set_max_queued_request_bytes(config_.max_queued_request_bytes);
  replier_->Send(op, reply);
}

void Requests::BeginMake(std::unique_ptr<Op>* op_ptr) {
  // check everything, make the first env here (it validates the options),
  // then have the workers make their shards; the handle is registered only
  // once every shard exists
  Op& op = **op_ptr;
  const v1::Make& make = op.request.make();
  if (registry_.FindSpec(make.env_id()) == nullptr) {
    registry_.Make(make.env_id(), Options());  // throws NotFound listing the ids
    throw NotFound("unknown env id '" + make.env_id() + "'");
  }
  const int64_t n = make.num_envs() == 0 ? 1 : make.num_envs();
  // env i's seed stream starts at seed + i (docs/design.md §2.4)
  CheckSeedSpan("Make.seed", make.seed(), static_cast<uint64_t>(n), "envs");
  if (n <= config_.max_batch) host_->MakeRoom(op.client, n);
  table_->CheckRoomFor(op.client, n);
  op.options = OptionsFromWire(make.options());
  std::unique_ptr<Env> first = registry_.Make(make.env_id(), op.options);
  op.teacher_options = OptionsFromWire(make.teacher_options());
  if (!make.label_with_teacher().empty()) {
    teachers_.Make(make.label_with_teacher(), *first, op.teacher_options);  // validates
  } else if (!op.teacher_options.empty()) {
    throw InvalidArgument("teacher_options given without label_with_teacher");
  }
  // the compute of one Step of this handle (docs/design.md §11.9)
  const int64_t step_substeps = n * first->physics_substeps();
  if (step_substeps > config_.max_step_substeps) {
    throw ResourceExhausted(
        "a Step of " + std::to_string(n) + " envs x " + std::to_string(first->physics_substeps()) +
        " physics substeps (dt / physics_dt) = " + std::to_string(step_substeps) +
        " substeps exceeds the server's limit of " + std::to_string(config_.max_step_substeps) +
        " per Step (--max-step-substeps); make fewer envs per handle, use a larger physics_dt, "
        "or restart the server with a larger --max-step-substeps");
  }
  op.spec = first->spec();
  op.num_envs = static_cast<int>(n);

  // contiguous shards on the least loaded workers
  const int workers = threads();
  const int shards = static_cast<int>(std::min<int64_t>(n, workers));
  std::vector<int> order(workers);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [this](int a, int b) { return worker_load_[a] < worker_load_[b]; });
  for (int s = 0; s < shards; ++s) {
    auto job = std::make_unique<Job>();
    job->kind = JobKind::kMake;
    job->worker = order[s];
    job->client = ClientTag(op.client);
    job->owner = &op;
    job->registry = &registry_;
    job->env_id = &make.env_id();
    job->options = &op.options;
    job->teachers = &teachers_;
    job->teacher_id = &make.label_with_teacher();
    job->teacher_options = &op.teacher_options;
    job->seed = make.seed();
    job->begin = static_cast<int>(s * n / shards);
    job->count = static_cast<int>((s + 1) * n / shards) - job->begin;
    if (s == 0) job->first_env = std::move(first);
    worker_load_[job->worker] += job->count;
    op.jobs.push_back(std::move(job));
  }
  table_->BeginMake(op.client, n);
  cache_->MarkInFlight(op.client, op.request.request_id());
  op.new_handle = table_->NewHandleId();
  op.pending = shards;
  Op* raw = op_ptr->get();
  pending_makes_.emplace(raw, std::move(*op_ptr));
  DispatchAll(&op.jobs);
}

void Requests::FinishMake(Op* raw) {
  // register the handle, or undo the Make if any shard failed
  std::unique_ptr<Op> op = std::move(pending_makes_.at(raw));
  pending_makes_.erase(raw);
  const Job* failed = nullptr;
  for (const auto& job : op->jobs) {
    if (job->code != ErrorCode::kOk && failed == nullptr) failed = job.get();
  }
  table_->EndMake(op->client, op->num_envs, failed == nullptr);
  if (failed != nullptr) {
    for (const auto& job : op->jobs) {
      worker_load_[job->worker] -= job->count;
      if (job->shard != nullptr) SendDetachedClose(job->worker, job->shard);
    }
    replier_->SendError(*op, failed->code, failed->message);
    return;
  }

  auto h = std::make_unique<Handle>();
  h->id = op->new_handle;
  h->owner = op->client;
  h->last_used = Clock::now();
  h->spec = op->spec;
  h->num_envs = op->num_envs;
  h->obs_dim = h->spec.observation_space.dim();
  h->act_dim = h->spec.action_space.dim();
  h->jobs = std::vector<Job>(op->jobs.size());
  for (size_t s = 0; s < op->jobs.size(); ++s) {
    Job& job = h->jobs[s];
    job.worker = op->jobs[s]->worker;
    job.client = op->jobs[s]->client;
    job.owner = h.get();
    job.shard = op->jobs[s]->shard;
    job.begin = op->jobs[s]->begin;
    job.count = op->jobs[s]->count;
  }

  v1::Reply reply;
  reply.set_request_id(op->request.request_id());
  v1::MakeReply* out = reply.mutable_make();
  out->set_handle(h->id);
  out->set_num_envs(static_cast<uint32_t>(h->num_envs));
  SpecToWire(h->spec, out->mutable_spec());
  table_->Add(std::move(h));
  replier_->Send(*op, reply);
}

void Requests::BeginReset(Handle* h, std::unique_ptr<Op>* op) {
  // validate seeds and start states, then reset every shard
  const v1::Reset& reset = (*op)->request.reset();
  const int n = h->num_envs;
  const std::string what =
      "Reset of handle " + std::to_string(h->id) + " (" + std::to_string(n) + " envs)";
  if (!reset.options().empty()) {
    throw InvalidArgument(what +
                          ": per-reset options are not supported yet; pass options "
                          "to Make");
  }
  if (reset.seeds_size() > 1 && reset.seeds_size() != n) {
    throw InvalidArgument(what +
                          " takes 0 seeds (each env continues its seed stream), 1 "
                          "(env i gets seed + i) or one per env, got " +
                          std::to_string(reset.seeds_size()));
  }
  if (reset.seeds_size() == 1) {
    CheckSeedSpan("Reset.seeds[0]", reset.seeds(0), static_cast<uint64_t>(n), "envs");
  }
  if (reset.initial_states_size() > 1 && reset.initial_states_size() != n) {
    throw InvalidArgument(what +
                          " takes 0 initial states (start distribution), 1 (every "
                          "env) or one per env, got " +
                          std::to_string(reset.initial_states_size()));
  }
  for (int k = 0; k < reset.initial_states_size(); ++k) {
    const auto& values = reset.initial_states(k).values();
    if (values.size() != h->spec.state_dim) {
      std::string names;
      for (const std::string& name : h->spec.state_names) {
        names += (names.empty() ? "" : ", ") + name;
      }
      throw InvalidArgument(what + ": initial_states[" + std::to_string(k) + "] has " +
                            std::to_string(values.size()) + " values; " + h->spec.id +
                            " states have state_dim = " + std::to_string(h->spec.state_dim) + " (" +
                            names + ")");
    }
    for (int c = 0; c < values.size(); ++c) {
      if (!std::isfinite(values[c])) {
        throw InvalidArgument(what + ": initial_states[" + std::to_string(k) + "][" +
                              std::to_string(c) + "] is not finite");
      }
    }
  }

  v1::ResetReply* out = h->reset_reply.mutable_reset();
  if (out->obs_size() != n * h->obs_dim) out->mutable_obs()->Resize(n * h->obs_dim, 0.0);
  if (out->infos_size() != n) {
    h->reset_infos.clear();
    for (int i = 0; i < n; ++i) h->reset_infos.push_back(out->add_infos());
  }
  double* obs = out->mutable_obs()->mutable_data();
  v1::Info** infos = h->reset_infos.data();
  for (Job& job : h->jobs) {
    job.kind = JobKind::kReset;
    job.reset = &reset;
    job.obs = obs + job.begin * h->obs_dim;
    job.infos = infos + job.begin;
  }
  h->current = std::move(*op);
  h->pending = static_cast<int>(h->jobs.size());
  awaiting_shards_ = h->last_run_time < kSpinWorthyRun;
  DispatchAll(&h->jobs);
}

void Requests::BeginStep(Handle* h, std::unique_ptr<Op>* op) {
  // validate the whole batch before any env is touched
  const v1::Step& step = (*op)->request.step();
  const int n = h->num_envs;
  const auto what = [h] { return "Step on handle " + std::to_string(h->id); };
  if (!h->reset_done) throw FailedPrecondition(what() + ": call Reset first");
  const int expected = n * h->act_dim;
  if (step.actions_size() != expected) {
    throw InvalidArgument(what() + " expects num_envs x act_dim = " + std::to_string(n) + " x " +
                          std::to_string(h->act_dim) + " = " + std::to_string(expected) +
                          " actions, got " + std::to_string(step.actions_size()));
  }
  const double* actions = step.actions().data();
  for (int k = 0; k < expected; ++k) {
    if (!std::isfinite(actions[k])) {
      const int c = k % h->act_dim;
      const auto& names = h->spec.action_space.names;
      throw InvalidArgument(
          what() + ": action of env " + std::to_string(k / h->act_dim) + ", component " +
          std::to_string(c) + (c < static_cast<int>(names.size()) ? " (" + names[c] + ")" : "") +
          " is " + (std::isnan(actions[k]) ? "NaN" : "infinite") + "; actions must be finite");
    }
  }
  if (n == 1 && h->episode_over) {
    throw FailedPrecondition(what() + ": episode is over; call Reset");
  }

  // the workers write the outputs in place and their Info records (the
  // reply's bytes are put together in SendStepReply)
  StepBuffers& out = h->step_out;
  if (out.rewards.size() != static_cast<size_t>(n)) {
    out.obs.assign(static_cast<size_t>(n) * h->obs_dim, 0.0);
    out.rewards.assign(n, 0.0);
    out.terminated.reset(new bool[n]());
    out.truncated.reset(new bool[n]());
  }
  for (Job& job : h->jobs) {
    job.kind = JobKind::kStep;
    job.actions = actions + job.begin * h->act_dim;
    job.autoreset = n > 1;
    job.obs = out.obs.data() + job.begin * h->obs_dim;
    job.rewards = out.rewards.data() + job.begin;
    job.terminated = out.terminated.get() + job.begin;
    job.truncated = out.truncated.get() + job.begin;
  }
  h->current = std::move(*op);
  h->pending = static_cast<int>(h->jobs.size());
  if (h->last_was_step && h->last_run_time < kFrontEndStep && host_->FrontEndIdle()) {
    // the other shards to their workers, the first one here meanwhile (cut
    // after kFrontEndStep, its rest to its worker), then a spin on the others
    for (size_t s = 1; s < h->jobs.size(); ++s) host_->Dispatch(&h->jobs[s]);
    host_->RunHere(&h->jobs.front(), kFrontEndStep);
    awaiting_shards_ = h->jobs.size() > 1;
    return;
  }
  awaiting_shards_ = h->last_run_time < kSpinWorthyRun;
  DispatchAll(&h->jobs);
}

void Requests::FinishHandleOp(Handle* h) {
  // reply, then serve whatever waited behind this request
  std::unique_ptr<Op> op = std::move(h->current);
  const bool is_reset = op->request.has_reset();
  const Job* failed = nullptr;
  for (const Job& job : h->jobs) {
    if (job.code != ErrorCode::kOk && failed == nullptr) failed = &job;
  }
  h->episode_over = h->jobs.front().episode_over;
  h->last_run_time = Clock::duration::zero();
  for (const Job& job : h->jobs) h->last_run_time = std::max(h->last_run_time, job.run_time);
  h->last_was_step = !is_reset;
  if (failed != nullptr) {
    replier_->SendError(*op, failed->code, failed->message);
  } else if (is_reset) {
    h->reset_done = true;
    h->reset_reply.set_request_id(op->request.request_id());
    replier_->Send(*op, h->reset_reply);
  } else {
    SendStepReply(*h, *op);
  }
  DrainQueue(h->id);
}

void Requests::SendStepReply(const Handle& h, const Op& op) {
  // the packed arrays and the shards' Info records, in env order, into one
  // message (server/step_reply_writer.h)
  const StepBuffers& out = h.step_out;
  info_parts_.clear();
  for (const Job& job : h.jobs) info_parts_.push_back(&job.info_records);
  StepReplyParts parts;
  parts.request_id = op.request.request_id();
  parts.num_envs = h.num_envs;
  parts.obs_dim = h.obs_dim;
  parts.obs = out.obs.data();
  parts.rewards = out.rewards.data();
  parts.terminated = out.terminated.get();
  parts.truncated = out.truncated.get();
  parts.info_parts = info_parts_.data();
  parts.num_parts = static_cast<int>(info_parts_.size());
  zmq::message_t body(StepReplySize(parts));
  WriteStepReply(parts, static_cast<uint8_t*>(body.data()));
  replier_->SendSerialized(op, &body);
}

void Requests::DrainQueue(uint64_t id) {
  for (;;) {
    Handle* h = table_->Find(id);
    if (h == nullptr || h->current != nullptr || h->queue.empty()) return;
    std::unique_ptr<Op> op = std::move(h->queue.front());
    h->queue.pop_front();
    host_->ProcessOp(std::move(op));
  }
}

void Requests::Close(Handle* h, std::unique_ptr<Op>* op) {
  std::deque<std::unique_ptr<Op>> waiting = Release(h);
  v1::Reply reply;
  reply.set_request_id((*op)->request.request_id());
  reply.mutable_close();
  replier_->Send(**op, reply);
  // requests queued behind the Close now find no handle
  for (auto& next : waiting) host_->ProcessOp(std::move(next));
}

std::deque<std::unique_ptr<Op>> Requests::Release(Handle* h) {
  // the envs are freed by their workers; the handle is gone at once
  for (const Job& job : h->jobs) {
    worker_load_[job.worker] -= job.count;
    SendDetachedClose(job.worker, job.shard);
  }
  cache_->ForgetHandle(h->id);
  return table_->Remove(h);
}

void Requests::SendDetachedClose(int worker, Shard* shard) {
  auto job = std::make_unique<Job>();
  job->kind = JobKind::kClose;
  job->worker = worker;
  job->shard = shard;
  Job* raw = job.get();
  detached_jobs_.emplace(raw, std::move(job));
  host_->Dispatch(raw);
}

void Requests::OnJobDone(Job* job) {
  switch (job->kind) {
    case JobKind::kClose:
      if (job->code != ErrorCode::kOk) log_("closing a shard failed: " + job->message);
      detached_jobs_.erase(job);
      return;
    case JobKind::kMake: {
      Op* op = static_cast<Op*>(job->owner);
      if (--op->pending == 0) FinishMake(op);
      return;
    }
    case JobKind::kReset:
    case JobKind::kStep: {
      Handle* h = static_cast<Handle*>(job->owner);
      if (--h->pending == 0) FinishHandleOp(h);
      return;
    }
  }
}

void Requests::Clear() {
  pending_makes_.clear();
  detached_jobs_.clear();
}

}  // namespace server_internal
}  // namespace demogym
