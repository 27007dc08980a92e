#include "server/episode_wire.h"

#include <cstring>
#include <functional>

#include "core/status.h"
#include "server/wire_writer.h"

namespace demogym {
namespace server_internal {
namespace {

// Episode's fields (proto/demogym.proto)
enum EpisodeField : uint32_t {
  kSeed = 1,
  kInitialState = 2,
  kSteps = 3,
  kObservations = 4,
  kActions = 5,
  kTeacherActions = 6,
  kRewards = 7,
  kTerminations = 8,
  kTruncations = 9,
  kSuccess = 10,
  kStates = 11,
  kActedBy = 12,
};

// A v1::Reply: request_id, then the body's field (demonstrate 16, evaluate
// 17) holding `body_head` followed by `records_size` bytes of records that
// `write_records` writes.
std::string ReplyBytes(uint64_t request_id, uint32_t body_field, const std::string& body_head,
                       size_t records_size, const std::function<void(WireWriter*)>& write_records) {
  const size_t total = VarintFieldSize(1, request_id) +
                       MessageFieldSize(body_field, body_head.size() + records_size);
  std::string out(total, '\0');
  WireWriter w(reinterpret_cast<uint8_t*>(out.data()));
  w.VarintField(1, request_id);
  w.Header(body_field, body_head.size() + records_size);
  w.Bytes(body_head.data(), body_head.size());
  write_records(&w);
  if (w.at() != reinterpret_cast<uint8_t*>(out.data()) + total) {
    throw Internal("a reply's bytes came out at the wrong length");
  }
  return out;
}

// The value counts of an episode's fields, which give its size on the wire.
struct EpisodeCounts {
  uint64_t seed = 0;
  uint64_t steps = 0;
  size_t initial = 0, observations = 0, actions = 0, teacher_actions = 0, rewards = 0;
  size_t terminations = 0, truncations = 0, states = 0, acted_by = 0;
  bool success = false;
};

EpisodeCounts CountsOf(const Trajectory& t) {
  EpisodeCounts c;
  c.seed = t.seed;
  c.steps = static_cast<uint32_t>(t.steps());
  c.initial = static_cast<size_t>(t.initial_state.size());
  c.observations = static_cast<size_t>(t.observations.size());
  c.actions = static_cast<size_t>(t.actions.size());
  c.teacher_actions = static_cast<size_t>(t.controller_actions.size());
  c.rewards = static_cast<size_t>(t.rewards.size());
  c.terminations = t.terminations.size();
  c.truncations = t.truncations.size();
  c.states = static_cast<size_t>(t.states.size());
  c.acted_by = t.acted_by.size();
  c.success = t.success;
  return c;
}

// bytes of a v1::Episode with these counts
size_t EpisodeSize(const EpisodeCounts& c) {
  return VarintFieldSize(kSeed, c.seed) + PackedSize(kInitialState, 8 * c.initial) +
         VarintFieldSize(kSteps, c.steps) + PackedSize(kObservations, 8 * c.observations) +
         PackedSize(kActions, 8 * c.actions) + PackedSize(kTeacherActions, 8 * c.teacher_actions) +
         PackedSize(kRewards, 8 * c.rewards) + PackedSize(kTerminations, c.terminations) +
         PackedSize(kTruncations, c.truncations) + VarintFieldSize(kSuccess, c.success ? 1 : 0) +
         PackedSize(kStates, 8 * c.states) + PackedSize(kActedBy, c.acted_by);
}

// every field of `t` in number order
void WriteEpisode(const Trajectory& t, WireWriter* w) {
  w->VarintField(kSeed, t.seed);
  w->Doubles(kInitialState, t.initial_state);
  w->VarintField(kSteps, static_cast<uint32_t>(t.steps()));
  w->Rows(kObservations, t.observations);
  w->Rows(kActions, t.actions);
  w->Rows(kTeacherActions, t.controller_actions);
  w->Doubles(kRewards, t.rewards);
  w->Bools(kTerminations, t.terminations.data(), t.terminations.size());
  w->Bools(kTruncations, t.truncations.data(), t.truncations.size());
  w->VarintField(kSuccess, t.success ? 1 : 0);
  w->Rows(kStates, t.states);
  w->Bools(kActedBy, t.acted_by.data(), t.acted_by.size());
}

constexpr uint32_t kEpisodes = 3;      // DemonstrateReply.episodes
constexpr uint32_t kDemonstrate = 16;  // Reply.demonstrate

}  // namespace

std::string EpisodeBytes(const Trajectory& t) {
  std::string out(EpisodeSize(CountsOf(t)), '\0');
  WireWriter w(reinterpret_cast<uint8_t*>(out.data()));
  WriteEpisode(t, &w);
  return out;
}

DemonstrateReplyWriter::DemonstrateReplyWriter(uint64_t request_id,
                                               const v1::DemonstrateReply& header,
                                               const std::vector<uint64_t>& seeds,
                                               const EpisodeShape& shape)
    : request_id_(request_id), header_(header) {
  // each episode's room: its record at the full length (the largest it can be)
  const int n = static_cast<int>(seeds.size());
  room_.resize(n);
  used_.assign(n, 0);
  size_.assign(n, 0);
  overflow_.resize(n);
  size_t records = 0;
  for (int k = 0; k < n; ++k) {
    EpisodeCounts c;
    const size_t steps = static_cast<size_t>(shape.max_steps);
    c.seed = seeds[k];
    c.steps = steps;
    c.initial = shape.state_dim;
    c.observations = (steps + 1) * shape.obs_dim;
    c.actions = steps * shape.act_dim;
    c.teacher_actions = (steps + 1) * shape.act_dim;
    c.rewards = c.terminations = c.truncations = steps;
    c.states = (steps + 1) * shape.state_dim;
    c.acted_by = shape.acted_by ? steps : 0;
    c.success = true;
    room_[k] = MessageFieldSize(kEpisodes, EpisodeSize(c));
    records += room_[k];
  }
  // the reply at the full length: request_id, the body's header, the rooms
  const std::string head = header_.SerializeAsString();
  bytes_.assign(
      VarintFieldSize(1, request_id) + MessageFieldSize(kDemonstrate, head.size() + records), '\0');
  WireWriter w(reinterpret_cast<uint8_t*>(bytes_.data()));
  w.VarintField(1, request_id);
  w.Header(kDemonstrate, head.size() + records);
  w.Bytes(head.data(), head.size());
  offset_.resize(n);
  size_t at = static_cast<size_t>(w.at() - reinterpret_cast<uint8_t*>(bytes_.data()));
  prefix_ = at - head.size();
  head_size_ = head.size();
  for (int k = 0; k < n; ++k) {
    offset_[k] = at;
    at += room_[k];
  }
}

void DemonstrateReplyWriter::Write(int k, const Trajectory& t) {
  // in its room when it fits (it does unless the shape was wrong), else aside
  const size_t size = EpisodeSize(CountsOf(t));
  const size_t record = MessageFieldSize(kEpisodes, size);
  if (record > room_[k]) {
    overflow_[k] = EpisodeBytes(t);
    used_[k] = 0;
    return;
  }
  WireWriter w(reinterpret_cast<uint8_t*>(bytes_.data()) + offset_[k]);
  w.Header(kEpisodes, size);
  WriteEpisode(t, &w);
  used_[k] = record;
  size_[k] = size;
}

std::string DemonstrateReplyWriter::Finish() {
  // every episode at the full length: the bytes as they are
  const int n = static_cast<int>(room_.size());
  bool full = true, fits = true;
  size_t records = 0;
  for (int k = 0; k < n; ++k) {
    full = full && used_[k] == room_[k];
    fits = fits && used_[k] > 0;
    records += used_[k];
  }
  if (full) return std::move(bytes_);
  if (!fits) {
    // an episode larger than its room: the episodes' bytes, then the reply from them
    std::vector<std::string> episodes(n);
    for (int k = 0; k < n; ++k) {
      if (used_[k] == 0) {
        episodes[k] = std::move(overflow_[k]);
        continue;
      }
      // the record's tag and length, then the episode's bytes
      episodes[k] = bytes_.substr(offset_[k] + used_[k] - size_[k], size_[k]);
    }
    return DemonstrateReplyBytes(request_id_, header_, episodes);
  }
  // shorter episodes: a new prefix, the records moved down over the gaps
  uint8_t* base = reinterpret_cast<uint8_t*>(bytes_.data());
  const std::string head = bytes_.substr(prefix_, head_size_);
  WireWriter w(base);
  w.VarintField(1, request_id_);
  w.Header(kDemonstrate, head.size() + records);
  w.Bytes(head.data(), head.size());
  size_t at = static_cast<size_t>(w.at() - base);
  for (int k = 0; k < n; ++k) {
    std::memmove(base + at, base + offset_[k], used_[k]);
    at += used_[k];
  }
  bytes_.resize(at);
  return std::move(bytes_);
}

std::string DemonstrateReplyBytes(uint64_t request_id, const v1::DemonstrateReply& header,
                                  const std::vector<std::string>& episodes) {
  // DemonstrateReply.episodes (3) is its last field: the header's fields,
  // then an episode record after the other
  size_t records = 0;
  for (const std::string& e : episodes) records += MessageFieldSize(kEpisodes, e.size());
  return ReplyBytes(request_id, kDemonstrate, header.SerializeAsString(), records,
                    [&](WireWriter* w) {
                      for (const std::string& e : episodes) {
                        w->Header(kEpisodes, e.size());
                        w->Bytes(e.data(), e.size());
                      }
                    });
}

std::string EvaluateReplyBytes(uint64_t request_id, const v1::EvaluateReply& header,
                               const std::vector<std::string>* trajectories) {
  // EvaluateReply.outcomes (5) is its last field, EpisodeOutcome.trajectory
  // (9) the outcome's: the other fields, then each outcome with its
  // trajectory record appended
  constexpr uint32_t kOutcomes = 5, kTrajectory = 9, kEvaluate = 17;
  const int n = header.outcomes_size();
  if (trajectories != nullptr && static_cast<int>(trajectories->size()) != n) {
    throw Internal("an Evaluate reply needs one trajectory per outcome");
  }
  v1::EvaluateReply head = header;
  head.clear_outcomes();
  std::vector<std::string> outcomes(n);
  size_t records = 0;
  for (int i = 0; i < n; ++i) {
    outcomes[i] = header.outcomes(i).SerializeAsString();
    const size_t trajectory =
        trajectories != nullptr ? MessageFieldSize(kTrajectory, (*trajectories)[i].size()) : 0;
    records += MessageFieldSize(kOutcomes, outcomes[i].size() + trajectory);
  }
  return ReplyBytes(request_id, kEvaluate, head.SerializeAsString(), records, [&](WireWriter* w) {
    for (int i = 0; i < n; ++i) {
      const std::string* t = trajectories != nullptr ? &(*trajectories)[i] : nullptr;
      const size_t trajectory = t != nullptr ? MessageFieldSize(kTrajectory, t->size()) : 0;
      w->Header(kOutcomes, outcomes[i].size() + trajectory);
      w->Bytes(outcomes[i].data(), outcomes[i].size());
      if (t != nullptr) {
        w->Header(kTrajectory, t->size());
        w->Bytes(t->data(), t->size());
      }
    }
  });
}

}  // namespace server_internal
}  // namespace demogym
