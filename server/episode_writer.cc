#include "server/episode_writer.h"

#include <cstring>
#include <functional>

#include "core/status.h"
#include "proto/field_layout.h"
#include "server/wire_writer.h"

namespace demogym {
namespace server_internal {
namespace {

constexpr uint32_t kRequestIdField = v1::Reply::kRequestIdFieldNumber;
constexpr uint32_t kDemonstrateField = v1::Reply::kDemonstrateFieldNumber;
constexpr uint32_t kEvaluateField = v1::Reply::kEvaluateFieldNumber;
constexpr uint32_t kEpisodesField = v1::DemonstrateReply::kEpisodesFieldNumber;
constexpr uint32_t kOutcomesField = v1::EvaluateReply::kOutcomesFieldNumber;
constexpr uint32_t kTrajectoryField = v1::EpisodeOutcome::kTrajectoryFieldNumber;

// A v1::Reply: request_id, then the body's field (demonstrate, evaluate)
// holding `body_head` followed by `records_size` bytes of records that
// `write_records` writes.
std::string ReplyBytes(uint64_t request_id, uint32_t body_field, const std::string& body_head,
                       size_t records_size, const std::function<void(WireWriter*)>& write_records) {
  const size_t total = VarintFieldSize(kRequestIdField, request_id) +
                       MessageFieldSize(body_field, body_head.size() + records_size);
  std::string out(total, '\0');
  WireWriter w(reinterpret_cast<uint8_t*>(out.data()));
  w.VarintField(kRequestIdField, request_id);
  w.Header(body_field, body_head.size() + records_size);
  w.Bytes(body_head.data(), body_head.size());
  write_records(&w);
  if (w.at() != reinterpret_cast<uint8_t*>(out.data()) + total) {
    throw Internal("a reply's bytes came out at the wrong length");
  }
  return out;
}

// bytes of `t` as a v1::Episode, and its fields in number order
size_t EpisodeSize(const Trajectory& t) { return MessageSize(t, layout::kEpisodeFields); }
void WriteEpisode(const Trajectory& t, WireWriter* w) {
  WriteMessage(t, layout::kEpisodeFields, w);
}

// An episode of `shape` at the full length, seeded `seed`, succeeding: the
// largest record an episode of the shape can take (its values are zero;
// only their counts size the record).
Trajectory LargestEpisode(const EpisodeShape& shape, uint64_t seed) {
  const Eigen::Index steps = shape.max_steps;
  const Eigen::Index obs = static_cast<Eigen::Index>(shape.obs_dim);
  const Eigen::Index act = static_cast<Eigen::Index>(shape.act_dim);
  const Eigen::Index state = static_cast<Eigen::Index>(shape.state_dim);
  Trajectory t;
  t.seed = seed;
  t.initial_state = Eigen::VectorXd::Zero(state);
  t.observations = Eigen::MatrixXd::Zero(steps + 1, obs);
  t.actions = Eigen::MatrixXd::Zero(steps, act);
  t.controller_actions = Eigen::MatrixXd::Zero(steps + 1, act);
  t.rewards = Eigen::VectorXd::Zero(steps);
  t.terminations.assign(static_cast<size_t>(steps), 0);
  t.truncations.assign(static_cast<size_t>(steps), 0);
  t.states = Eigen::MatrixXd::Zero(steps + 1, state);
  if (shape.acted_by) t.acted_by.assign(static_cast<size_t>(steps), 0);
  t.success = true;
  return t;
}

}  // namespace

std::string EpisodeBytes(const Trajectory& t) {
  std::string out(EpisodeSize(t), '\0');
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
  Trajectory largest = LargestEpisode(shape, 0);
  for (int k = 0; k < n; ++k) {
    largest.seed = seeds[k];
    room_[k] = MessageFieldSize(kEpisodesField, EpisodeSize(largest));
    records += room_[k];
  }
  // the reply at the full length: request_id, the body's header, the rooms
  const std::string head = header_.SerializeAsString();
  bytes_.assign(VarintFieldSize(kRequestIdField, request_id) +
                    MessageFieldSize(kDemonstrateField, head.size() + records),
                '\0');
  WireWriter w(reinterpret_cast<uint8_t*>(bytes_.data()));
  w.VarintField(kRequestIdField, request_id);
  w.Header(kDemonstrateField, head.size() + records);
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
  const size_t size = EpisodeSize(t);
  const size_t record = MessageFieldSize(kEpisodesField, size);
  if (record > room_[k]) {
    overflow_[k] = EpisodeBytes(t);
    used_[k] = 0;
    return;
  }
  WireWriter w(reinterpret_cast<uint8_t*>(bytes_.data()) + offset_[k]);
  w.Header(kEpisodesField, size);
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
  w.VarintField(kRequestIdField, request_id_);
  w.Header(kDemonstrateField, head.size() + records);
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
  // DemonstrateReply.episodes is its last field: the header's fields,
  // then an episode record after the other
  size_t records = 0;
  for (const std::string& e : episodes) records += MessageFieldSize(kEpisodesField, e.size());
  return ReplyBytes(request_id, kDemonstrateField, header.SerializeAsString(), records,
                    [&](WireWriter* w) {
                      for (const std::string& e : episodes) {
                        w->Header(kEpisodesField, e.size());
                        w->Bytes(e.data(), e.size());
                      }
                    });
}

std::string EvaluateReplyBytes(uint64_t request_id, const v1::EvaluateReply& header,
                               const std::vector<std::string>* trajectories) {
  // EvaluateReply.outcomes is its last field, EpisodeOutcome.trajectory
  // the outcome's: the other fields, then each outcome with its
  // trajectory record appended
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
        trajectories != nullptr ? MessageFieldSize(kTrajectoryField, (*trajectories)[i].size()) : 0;
    records += MessageFieldSize(kOutcomesField, outcomes[i].size() + trajectory);
  }
  return ReplyBytes(
      request_id, kEvaluateField, head.SerializeAsString(), records, [&](WireWriter* w) {
        for (int i = 0; i < n; ++i) {
          const std::string* t = trajectories != nullptr ? &(*trajectories)[i] : nullptr;
          const size_t trajectory =
              t != nullptr ? MessageFieldSize(kTrajectoryField, t->size()) : 0;
          w->Header(kOutcomesField, outcomes[i].size() + trajectory);
          w->Bytes(outcomes[i].data(), outcomes[i].size());
          if (t != nullptr) {
            w->Header(kTrajectoryField, t->size());
            w->Bytes(t->data(), t->size());
          }
        }
      });
}

}  // namespace server_internal
}  // namespace demogym
