// Serialized Demonstrate/Evaluate replies built from their episodes' bytes
// (docs/design.md §2): each episode is encoded as a v1::Episode message on
// the thread that ran it, as soon as it ends, and the reply is the message
// header followed by the episode records. The bytes equal protobuf's own
// serialization of the same v1::Reply byte for byte (fields in number order,
// packed repeated scalars, proto3 defaults omitted), so that a reply built
// here parses to the message TrajectoryToWire would have filled.
#ifndef DEMOGYM_SERVER_EPISODE_WIRE_H_
#define DEMOGYM_SERVER_EPISODE_WIRE_H_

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

#endif  // DEMOGYM_SERVER_EPISODE_WIRE_H_
