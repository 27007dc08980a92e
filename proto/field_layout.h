// The field layout of the messages the hand-written wire codecs write and
// read (docs/design.md §2.9), defined once: Info, Episode, StepReply and
// ResetReply as rows {field number, wire type, kind, member}. The numbers
// are protoc's `k…FieldNumber` constants of proto/demogym.proto; the wire
// type and kind follow from the C++ member's type; field_layout_test.cc
// checks every row against the schema's descriptor (each field once, in
// number order, of the matching type). The server's step reply and episode
// writers and the C++ client's step reply reader loop over these rows
// (ForEachField), so a field added to the schema needs its row here, and
// the test says so. clients/python/demogym/_field_layout.py holds the same
// rows for Python, built from the descriptors.
#ifndef DEMOGYM_PROTO_FIELD_LAYOUT_H_
#define DEMOGYM_PROTO_FIELD_LAYOUT_H_

#include <Eigen/Core>
#include <cstdint>
#include <tuple>
#include <vector>

#include "core/trajectory.h"
#include "envs/common/env.h"
#include "proto/demogym.pb.h"

namespace demogym {
namespace layout {

// Protobuf's wire types: the low three bits of a field's tag.
enum class WireType : uint32_t { kVarint = 0, kLengthDelimited = 2 };

// How a field's value is held in C++ and goes on the wire.
enum class FieldKind {
  kBool,        // bool: a varint 0 or 1
  kUint32,      // int: a uint32 varint (negative values go as 0)
  kUint64,      // uint64_t: a uint64 varint
  kCount,       // a const method's int (Trajectory::steps): a uint32 varint
  kDoubles,     // Eigen::VectorXd, or a pointer to doubles: packed doubles
  kDoubleRows,  // Eigen::MatrixXd row after row: packed doubles
  kBools,       // std::vector<uint8_t> or a pointer to flags: packed bools
  kMessages,    // repeated message: one length-delimited record each
};

constexpr uint32_t Tag(int number, WireType type) {
  return (static_cast<uint32_t>(number) << 3) | static_cast<uint32_t>(type);
}

constexpr WireType WireTypeOf(FieldKind kind) {
  return kind == FieldKind::kBool || kind == FieldKind::kUint32 || kind == FieldKind::kUint64 ||
                 kind == FieldKind::kCount
             ? WireType::kVarint
             : WireType::kLengthDelimited;
}

// The kind of a member of type M.
template <typename M>
struct KindOf;
template <>
struct KindOf<bool> {
  static constexpr FieldKind kKind = FieldKind::kBool;
};
template <>
struct KindOf<int> {
  static constexpr FieldKind kKind = FieldKind::kUint32;
};
template <>
struct KindOf<uint64_t> {
  static constexpr FieldKind kKind = FieldKind::kUint64;
};
template <>
struct KindOf<int() const> {
  static constexpr FieldKind kKind = FieldKind::kCount;
};
template <>
struct KindOf<Eigen::VectorXd> {
  static constexpr FieldKind kKind = FieldKind::kDoubles;
};
template <>
struct KindOf<Eigen::MatrixXd> {
  static constexpr FieldKind kKind = FieldKind::kDoubleRows;
};
template <>
struct KindOf<std::vector<uint8_t>> {
  static constexpr FieldKind kKind = FieldKind::kBools;
};

// One field of a message held by `Member Struct::*member`.
template <typename Struct, typename Member>
struct Field {
  int number;
  WireType wire_type;
  FieldKind kind;
  Member Struct::*member;
  const char* name;  // the schema's name of the field
  constexpr uint32_t tag() const { return Tag(number, wire_type); }
};

template <typename Struct, typename Member>
constexpr Field<Struct, Member> MakeField(int number, const char* name, Member Struct::*member) {
  constexpr FieldKind kind = KindOf<Member>::kKind;
  return {number, WireTypeOf(kind), kind, member, name};
}

// Calls f(row) for every row of `fields` (a tuple), in order.
template <typename Fields, typename F>
void ForEachField(const Fields& fields, F&& f) {
  std::apply([&](const auto&... field) { (f(field), ...); }, fields);
}

// Calls f(row) for the first row whose tag is `tag`; false when none is.
template <typename Fields, typename F>
bool ForFieldOfTag(const Fields& fields, uint32_t tag, F&& f) {
  return std::apply(
      [&](const auto&... field) { return ((field.tag() == tag && (f(field), true)) || ...); },
      fields);
}

// Info (StepInfo), in field-number order.
inline constexpr auto kInfoFields = std::make_tuple(
    MakeField(v1::Info::kActionClippedFieldNumber, "action_clipped", &StepInfo::action_clipped),
    MakeField(v1::Info::kHasSuccessFieldNumber, "has_success", &StepInfo::has_success),
    MakeField(v1::Info::kSuccessFieldNumber, "success", &StepInfo::success),
    MakeField(v1::Info::kAutoresetFieldNumber, "autoreset", &StepInfo::autoreset),
    MakeField(v1::Info::kEpisodeSeedFieldNumber, "episode_seed", &StepInfo::episode_seed),
    MakeField(v1::Info::kElapsedStepsFieldNumber, "elapsed_steps", &StepInfo::elapsed_steps),
    MakeField(v1::Info::kStateFieldNumber, "state", &StepInfo::state),
    MakeField(v1::Info::kTeacherActionFieldNumber, "teacher_action", &StepInfo::teacher_action),
    MakeField(v1::Info::kAppliedActionFieldNumber, "applied_action", &StepInfo::applied_action));

// Episode (Trajectory), in field-number order; steps is T, rewards' length.
inline constexpr auto kEpisodeFields = std::make_tuple(
    MakeField(v1::Episode::kSeedFieldNumber, "seed", &Trajectory::seed),
    MakeField(v1::Episode::kInitialStateFieldNumber, "initial_state", &Trajectory::initial_state),
    MakeField(v1::Episode::kStepsFieldNumber, "steps", &Trajectory::steps),
    MakeField(v1::Episode::kObservationsFieldNumber, "observations", &Trajectory::observations),
    MakeField(v1::Episode::kActionsFieldNumber, "actions", &Trajectory::actions),
    MakeField(v1::Episode::kTeacherActionsFieldNumber, "teacher_actions",
              &Trajectory::controller_actions),
    MakeField(v1::Episode::kRewardsFieldNumber, "rewards", &Trajectory::rewards),
    MakeField(v1::Episode::kTerminationsFieldNumber, "terminations", &Trajectory::terminations),
    MakeField(v1::Episode::kTruncationsFieldNumber, "truncations", &Trajectory::truncations),
    MakeField(v1::Episode::kSuccessFieldNumber, "success", &Trajectory::success),
    MakeField(v1::Episode::kStatesFieldNumber, "states", &Trajectory::states),
    MakeField(v1::Episode::kActedByFieldNumber, "acted_by", &Trajectory::acted_by));

// The arrays of a StepReply or ResetReply. Their holders differ by side
// (the server's StepReplyParts, the client's BatchArrays), so a row names
// the array and each side maps it to its member.
enum class BatchArray { kObs, kRewards, kTerminated, kTruncated, kInfos };

struct BatchField {
  int number;
  WireType wire_type;
  FieldKind kind;
  BatchArray member;
  const char* name;
  constexpr uint32_t tag() const { return Tag(number, wire_type); }
};

constexpr BatchField MakeBatchField(int number, const char* name, FieldKind kind,
                                    BatchArray member) {
  return {number, WireTypeOf(kind), kind, member, name};
}

// StepReply, in field-number order.
inline constexpr BatchField kStepReplyFields[] = {
    MakeBatchField(v1::StepReply::kObsFieldNumber, "obs", FieldKind::kDoubles, BatchArray::kObs),
    MakeBatchField(v1::StepReply::kRewardsFieldNumber, "rewards", FieldKind::kDoubles,
                   BatchArray::kRewards),
    MakeBatchField(v1::StepReply::kTerminatedFieldNumber, "terminated", FieldKind::kBools,
                   BatchArray::kTerminated),
    MakeBatchField(v1::StepReply::kTruncatedFieldNumber, "truncated", FieldKind::kBools,
                   BatchArray::kTruncated),
    MakeBatchField(v1::StepReply::kInfosFieldNumber, "infos", FieldKind::kMessages,
                   BatchArray::kInfos),
};

// ResetReply, in field-number order.
inline constexpr BatchField kResetReplyFields[] = {
    MakeBatchField(v1::ResetReply::kObsFieldNumber, "obs", FieldKind::kDoubles, BatchArray::kObs),
    MakeBatchField(v1::ResetReply::kInfosFieldNumber, "infos", FieldKind::kMessages,
                   BatchArray::kInfos),
};

}  // namespace layout
}  // namespace demogym

#endif  // DEMOGYM_PROTO_FIELD_LAYOUT_H_
