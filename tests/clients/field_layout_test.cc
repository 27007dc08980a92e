// proto/field_layout.h: its rows are the schema's fields (each once, in
// number order, of the matching type), and the hand-written writers
// (server/step_reply_writer.h, server/episode_writer.h) and reader
// (clients/cpp/step_reply_reader.h) carry every field of the descriptor:
// a message with every row away from its default comes out of the writers
// with every field set, as protobuf serializes it (InfoToWire,
// TrajectoryToWire), and back out of the reader and InfoFromWire equal.
#include "proto/field_layout.h"

#include <google/protobuf/descriptor.h>
#include <gtest/gtest.h>

#include <string>
#include <type_traits>
#include <vector>

#include "clients/cpp/step_reply_reader.h"
#include "proto/message_conversion.h"
#include "server/episode_writer.h"
#include "server/step_reply_writer.h"

namespace demogym {
namespace {

using google::protobuf::Descriptor;
using google::protobuf::FieldDescriptor;
using layout::FieldKind;
using layout::WireType;

// The schema's type of a field of `kind` (singular or repeated).
bool KindFits(FieldKind kind, const FieldDescriptor& f) {
  switch (kind) {
    case FieldKind::kBool:
      return !f.is_repeated() && f.type() == FieldDescriptor::TYPE_BOOL;
    case FieldKind::kUint32:
    case FieldKind::kCount:
      return !f.is_repeated() && f.type() == FieldDescriptor::TYPE_UINT32;
    case FieldKind::kUint64:
      return !f.is_repeated() && f.type() == FieldDescriptor::TYPE_UINT64;
    case FieldKind::kDoubles:
    case FieldKind::kDoubleRows:
      return f.is_packed() && f.type() == FieldDescriptor::TYPE_DOUBLE;
    case FieldKind::kBools:
      return f.is_packed() && f.type() == FieldDescriptor::TYPE_BOOL;
    case FieldKind::kMessages:
      return f.is_repeated() && f.type() == FieldDescriptor::TYPE_MESSAGE;
  }
  return false;
}

// Row i of a table against the descriptor's field of the i-th number.
template <typename Row>
void ExpectRowIsField(const Row& row, int i, const Descriptor& d) {
  ASSERT_LT(i, d.field_count()) << d.name() << " has fewer fields than rows";
  const FieldDescriptor& f = *d.field(i);
  EXPECT_EQ(row.number, f.number()) << d.name() << " row " << i;
  EXPECT_EQ(row.name, f.name()) << d.name() << " row " << i;
  EXPECT_TRUE(KindFits(row.kind, f)) << d.name() << "." << f.name() << ": another type";
  const WireType wire = f.is_packed() || f.type() == FieldDescriptor::TYPE_MESSAGE
                            ? WireType::kLengthDelimited
                            : WireType::kVarint;
  EXPECT_EQ(row.wire_type, wire) << d.name() << "." << f.name();
  if (i > 0) {
    EXPECT_LT(d.field(i - 1)->number(), f.number()) << "fields out of number order";
  }
}

template <typename Fields>
void ExpectTupleIsSchema(const Fields& fields, const Descriptor& d) {
  int i = 0;
  layout::ForEachField(fields, [&](const auto& row) { ExpectRowIsField(row, i++, d); });
  EXPECT_EQ(i, d.field_count()) << d.name() << ": a field of the schema has no row";
}

template <std::size_t N>
void ExpectArrayIsSchema(const layout::BatchField (&fields)[N], const Descriptor& d) {
  for (std::size_t i = 0; i < N; ++i) ExpectRowIsField(fields[i], static_cast<int>(i), d);
  EXPECT_EQ(static_cast<int>(N), d.field_count()) << d.name() << ": a field has no row";
}

TEST(FieldLayoutTest, RowsAreTheSchemasFields) {
  ExpectTupleIsSchema(layout::kInfoFields, *v1::Info::descriptor());
  ExpectTupleIsSchema(layout::kEpisodeFields, *v1::Episode::descriptor());
  ExpectArrayIsSchema(layout::kStepReplyFields, *v1::StepReply::descriptor());
  ExpectArrayIsSchema(layout::kResetReplyFields, *v1::ResetReply::descriptor());
}

// The member type of a row.
template <typename Row>
struct MemberOf;
template <typename S, typename M>
struct MemberOf<layout::Field<S, M>> {
  using type = M;
};

// Every row of `fields` of `s` away from its default (the k-th a little
// different from the others).
template <typename S, typename Fields>
void SetEveryRow(const Fields& fields, S* s) {
  int k = 0;
  layout::ForEachField(fields, [&](const auto& row) {
    using M = typename MemberOf<std::decay_t<decltype(row)>>::type;
    ++k;
    if constexpr (std::is_same_v<M, bool>) {
      s->*row.member = true;
    } else if constexpr (std::is_same_v<M, int>) {
      s->*row.member = 100 + k;
    } else if constexpr (std::is_same_v<M, uint64_t>) {
      s->*row.member = (uint64_t{1} << 60) + k;
    } else if constexpr (std::is_same_v<M, Eigen::VectorXd>) {
      s->*row.member = Eigen::VectorXd::Constant(2 + k % 3, 0.5 * k);
    } else if constexpr (std::is_same_v<M, Eigen::MatrixXd>) {
      s->*row.member = Eigen::MatrixXd::Constant(3, 2, -0.25 * k);
    } else if constexpr (std::is_same_v<M, std::vector<uint8_t>>) {
      s->*row.member = {1, 0, 1};
    }  // a count (steps) follows from the other members
  });
}

// The fields of `m` that hold only their default.
std::vector<std::string> DefaultFields(const google::protobuf::Message& m) {
  std::vector<std::string> out;
  const google::protobuf::Reflection& r = *m.GetReflection();
  for (int i = 0; i < m.GetDescriptor()->field_count(); ++i) {
    const FieldDescriptor* f = m.GetDescriptor()->field(i);
    if (f->is_repeated() ? r.FieldSize(m, f) == 0 : !r.HasField(m, f)) out.push_back(f->name());
  }
  return out;
}

TEST(FieldLayoutTest, WritersAndReaderCarryEveryInfoField) {
  StepInfo info;
  SetEveryRow(layout::kInfoFields, &info);
  std::string records;
  server_internal::AppendInfoRecord(info, &records);
  v1::StepReply body;
  ASSERT_TRUE(body.ParseFromString(records));
  ASSERT_EQ(body.infos_size(), 1);
  EXPECT_EQ(DefaultFields(body.infos(0)), std::vector<std::string>{});
  v1::Info expected;
  InfoToWire(info, &expected);
  EXPECT_EQ(body.infos(0).SerializeAsString(), expected.SerializeAsString());

  // a whole Step reply, every StepReply field set, read back by the client's reader
  const double obs[2] = {1.0, 2.0}, rewards[1] = {0.5};
  const bool terminated[1] = {true}, truncated[1] = {true};
  const std::string* parts[1] = {&records};
  server_internal::StepReplyParts p;
  p.request_id = 9;
  p.num_envs = 1;
  p.obs_dim = 2;
  p.obs = obs;
  p.rewards = rewards;
  p.terminated = terminated;
  p.truncated = truncated;
  p.info_parts = parts;
  p.num_parts = 1;
  std::string bytes(server_internal::StepReplySize(p), '\0');
  server_internal::WriteStepReply(p, reinterpret_cast<uint8_t*>(bytes.data()));
  v1::Reply reply;
  ASSERT_TRUE(reply.ParseFromString(bytes));
  EXPECT_EQ(DefaultFields(reply.step()), std::vector<std::string>{});

  WireReply wire;
  ASSERT_TRUE(ReadWireReply(bytes.data(), bytes.size(), &wire));
  BatchArrays arrays;
  std::vector<StepInfo> infos;
  ASSERT_TRUE(ReadBatchBody(wire, &arrays, &infos));
  EXPECT_EQ(arrays.num_obs, 2);
  EXPECT_EQ(arrays.num_rewards, 1);
  EXPECT_EQ(arrays.num_terminated, 1);
  EXPECT_EQ(arrays.num_truncated, 1);
  ASSERT_EQ(infos.size(), 1u);
  const StepInfo parsed = InfoFromWire(reply.step().infos(0));  // the Protobuf fallback
  layout::ForEachField(layout::kInfoFields, [&](const auto& row) {
    EXPECT_TRUE(infos[0].*row.member == info.*row.member) << row.name << " read otherwise";
    EXPECT_TRUE(parsed.*row.member == info.*row.member) << row.name << " converted otherwise";
  });
}

TEST(FieldLayoutTest, EpisodeWriterCarriesEveryEpisodeField) {
  Trajectory t;
  SetEveryRow(layout::kEpisodeFields, &t);
  v1::Episode e;
  ASSERT_TRUE(e.ParseFromString(server_internal::EpisodeBytes(t)));
  EXPECT_EQ(DefaultFields(e), std::vector<std::string>{});
  v1::Episode expected;
  TrajectoryToWire(t, &expected);
  EXPECT_EQ(e.SerializeAsString(), expected.SerializeAsString());
}

}  // namespace
}  // namespace demogym
