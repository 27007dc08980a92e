// Serialized Demonstrate/Evaluate replies built from their episodes' bytes
// (docs/design.md §2): each episode is encoded as a v1::Episode message on
// the thread that ran it, as soon as it ends, and the reply is the message
// header followed by the episode records. The bytes equal protobuf's own
// serialization of the same v1::Reply byte for byte (fields in number order,
// packed repeated scalars, proto3 defaults omitted), so that a reply built
// here parses to the message TrajectoryToWire would have filled.
#ifndef DEMOGYM_SERVER_EPISODE_WRITER_H_
#define DEMOGYM_SERVER_EPISODE_WRITER_H_

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/trajectory.h"
#include "proto/demogym.pb.h"

namespace demogym {
namespace server_internal {

// The bytes of `t` as a v1::Episode: TrajectoryToWire(t, &e) then
// e.SerializeAsString(), in one pass without the intermediate message.
std::string EpisodeBytes(const Trajectory& t);

// What bounds an episode's size: the env's dimensions, the episode length,
// and whether a pupil took part (acted_by).
struct EpisodeShape {
  size_t obs_dim = 0, act_dim = 0, state_dim = 0;
  int64_t max_steps = 0;
  bool acted_by = false;
};

// The bytes of a Demonstrate's reply (DemonstrateReplyBytes), written in
// place: each episode goes straight into its room in the reply, sized for
// the full episode length, as it ends (Write: one thread per episode at
// once, any order). Finish returns the bytes; shorter episodes are moved
// down over the gaps (no copy when every episode ran the full length).
class DemonstrateReplyWriter {
 public:
  // `header` holds the spec and first_episode; episode k is seeded seeds[k].
  DemonstrateReplyWriter(uint64_t request_id, const v1::DemonstrateReply& header,
                         const std::vector<uint64_t>& seeds, const EpisodeShape& shape);
  void Write(int k, const Trajectory& t);
  // Once every episode has been written.
  std::string Finish();

 private:
  uint64_t request_id_;
  v1::DemonstrateReply header_;
  std::string bytes_;
  std::size_t prefix_ = 0, head_size_ = 0;  // where the header's bytes are, and their size
  std::vector<std::size_t> offset_, room_;  // each episode's room
  std::vector<std::size_t> used_, size_;    // its record's bytes (0: aside), the episode's
  std::vector<std::string> overflow_;       // an episode larger than its room
};

// A v1::Reply {request_id, demonstrate = header with episodes appended}:
// `header` holds the spec and first_episode (no episodes), `episodes[i]`
// the EpisodeBytes of episode i.
std::string DemonstrateReplyBytes(uint64_t request_id, const v1::DemonstrateReply& header,
                                  const std::vector<std::string>& episodes);

// A v1::Reply {request_id, evaluate = header}: `header`'s outcomes carry no
// trajectory; with `trajectories` (one EpisodeBytes per outcome) outcome i
// gets trajectories[i] as its trajectory, without them none.
std::string EvaluateReplyBytes(uint64_t request_id, const v1::EvaluateReply& header,
                               const std::vector<std::string>* trajectories);

}  // namespace server_internal
}  // namespace demogym

#endif  // DEMOGYM_SERVER_EPISODE_WRITER_H_
