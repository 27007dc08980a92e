#include "server/episode_wire.h"

#include <google/protobuf/io/coded_stream.h>

#include <cstring>
#include <functional>

#include "core/status.h"

namespace demogym {
namespace server_internal {
namespace {

using google::protobuf::io::CodedOutputStream;

static_assert(sizeof(double) == 8, "doubles go on the wire as 8 bytes");

// wire types of a field's tag: (field << 3) | type
constexpr uint32_t kVarint = 0;
constexpr uint32_t kLengthDelimited = 2;

constexpr uint32_t Tag(uint32_t field, uint32_t type) { return (field << 3) | type; }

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

// bytes of a packed field of `payload` bytes (none when empty, as proto3)
size_t PackedSize(uint32_t field, size_t payload) {
  if (payload == 0) return 0;
  return CodedOutputStream::VarintSize32(Tag(field, kLengthDelimited)) +
         CodedOutputStream::VarintSize64(payload) + payload;
}

// bytes of a varint field (none when 0, as proto3)
size_t VarintFieldSize(uint32_t field, uint64_t value) {
  if (value == 0) return 0;
  return CodedOutputStream::VarintSize32(Tag(field, kVarint)) +
         CodedOutputStream::VarintSize64(value);
}

// Writes into a buffer sized beforehand.
class Writer {
 public:
  explicit Writer(uint8_t* at) : at_(at) {}
  uint8_t* at() const { return at_; }

  void Varint(uint64_t value) { at_ = CodedOutputStream::WriteVarint64ToArray(value, at_); }
  void VarintField(uint32_t field, uint64_t value) {
    if (value == 0) return;
    Varint(Tag(field, kVarint));
    Varint(value);
  }
  void Header(uint32_t field, size_t payload) {
    Varint(Tag(field, kLengthDelimited));
    Varint(payload);
  }
  void Bytes(const void* data, size_t size) {
    if (size > 0) std::memcpy(at_, data, size);
    at_ += size;
  }
  // a matrix row after row (row-major on the wire), as packed doubles
  void Rows(uint32_t field, const Eigen::MatrixXd& m) {
    if (m.size() == 0) return;
    Header(field, 8 * static_cast<size_t>(m.size()));
    for (Eigen::Index r = 0; r < m.rows(); ++r) {
      for (Eigen::Index c = 0; c < m.cols(); ++c) {
        const double value = m(r, c);
        std::memcpy(at_, &value, 8);
        at_ += 8;
      }
    }
  }
  void Doubles(uint32_t field, const Eigen::VectorXd& v) {
    if (v.size() == 0) return;
    Header(field, 8 * static_cast<size_t>(v.size()));
    Bytes(v.data(), 8 * static_cast<size_t>(v.size()));
  }
  // flags as packed bools (any nonzero byte is true)
  void Bools(uint32_t field, const std::vector<uint8_t>& flags) {
    if (flags.empty()) return;
    Header(field, flags.size());
    for (const uint8_t flag : flags) *at_++ = flag != 0 ? 1 : 0;
  }

 private:
  uint8_t* at_;
};

// bytes of a message field of `payload` bytes (written even when empty)
size_t MessageFieldSize(uint32_t field, size_t payload) {
  return CodedOutputStream::VarintSize32(Tag(field, kLengthDelimited)) +
         CodedOutputStream::VarintSize64(payload) + payload;
}

// A v1::Reply: request_id, then the body's field (demonstrate 16, evaluate
// 17) holding `body_head` followed by `records_size` bytes of records that
// `write_records` writes.
std::string ReplyBytes(uint64_t request_id, uint32_t body_field, const std::string& body_head,
                       size_t records_size, const std::function<void(Writer*)>& write_records) {
  const size_t total = VarintFieldSize(1, request_id) +
                       MessageFieldSize(body_field, body_head.size() + records_size);
  std::string out(total, '\0');
  Writer w(reinterpret_cast<uint8_t*>(out.data()));
  w.VarintField(1, request_id);
  w.Header(body_field, body_head.size() + records_size);
  w.Bytes(body_head.data(), body_head.size());
  write_records(&w);
  if (w.at() != reinterpret_cast<uint8_t*>(out.data()) + total) {
    throw Internal("a reply's bytes came out at the wrong length");
  }
  return out;
}

}  // namespace

std::string EpisodeBytes(const Trajectory& t) {
  // the size first, then every field in number order
  const auto doubles = [](Eigen::Index n) { return 8 * static_cast<size_t>(n); };
  const size_t size =
      VarintFieldSize(kSeed, t.seed) + PackedSize(kInitialState, doubles(t.initial_state.size())) +
      VarintFieldSize(kSteps, static_cast<uint32_t>(t.steps())) +
      PackedSize(kObservations, doubles(t.observations.size())) +
      PackedSize(kActions, doubles(t.actions.size())) +
      PackedSize(kTeacherActions, doubles(t.controller_actions.size())) +
      PackedSize(kRewards, doubles(t.rewards.size())) +
      PackedSize(kTerminations, t.terminations.size()) +
      PackedSize(kTruncations, t.truncations.size()) +
      VarintFieldSize(kSuccess, t.success ? 1 : 0) + PackedSize(kStates, doubles(t.states.size())) +
      PackedSize(kActedBy, t.acted_by.size());
  std::string out(size, '\0');
  Writer w(reinterpret_cast<uint8_t*>(out.data()));
  w.VarintField(kSeed, t.seed);
  w.Doubles(kInitialState, t.initial_state);
  w.VarintField(kSteps, static_cast<uint32_t>(t.steps()));
  w.Rows(kObservations, t.observations);
  w.Rows(kActions, t.actions);
  w.Rows(kTeacherActions, t.controller_actions);
  w.Doubles(kRewards, t.rewards);
  w.Bools(kTerminations, t.terminations);
  w.Bools(kTruncations, t.truncations);
  w.VarintField(kSuccess, t.success ? 1 : 0);
  w.Rows(kStates, t.states);
  w.Bools(kActedBy, t.acted_by);
  return out;
}

std::string DemonstrateReplyBytes(uint64_t request_id, const v1::DemonstrateReply& header,
                                  const std::vector<std::string>& episodes) {
  // DemonstrateReply.episodes (3) is its last field: the header's fields,
  // then an episode record after the other
  constexpr uint32_t kEpisodes = 3, kDemonstrate = 16;
  size_t records = 0;
  for (const std::string& e : episodes) records += MessageFieldSize(kEpisodes, e.size());
  return ReplyBytes(request_id, kDemonstrate, header.SerializeAsString(), records, [&](Writer* w) {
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
  return ReplyBytes(request_id, kEvaluate, head.SerializeAsString(), records, [&](Writer* w) {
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
