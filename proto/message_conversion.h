// Conversions between the wire messages (demogym.v1) and the C++ types the
// envs use. Shared by the server and the clients.
#ifndef DEMOGYM_PROTO_MESSAGE_CONVERSION_H_
#define DEMOGYM_PROTO_MESSAGE_CONVERSION_H_

#include <google/protobuf/map.h>

#include "core/options.h"
#include "core/status.h"
#include "core/trajectory.h"
#include "envs/common/env.h"
#include "proto/demogym.pb.h"

namespace demogym {

// Option values. FromWire throws InvalidArgument for an unset value.
OptionValue OptionValueFromWire(const v1::OptionValue& value);
void OptionValueToWire(const OptionValue& value, v1::OptionValue* out);
Options OptionsFromWire(const google::protobuf::Map<std::string, v1::OptionValue>& options);
void OptionsToWire(const Options& options,
                   google::protobuf::Map<std::string, v1::OptionValue>* out);

// Specs.
void SpaceToWire(const BoxSpace& space, v1::Space* out);
BoxSpace SpaceFromWire(const v1::Space& space);
void EnvSpecToWire(const EnvSpec& spec, v1::EnvSpec* out);
EnvSpec EnvSpecFromWire(const v1::EnvSpec& spec);

// Step information.
void InfoToWire(const StepInfo& info, v1::Info* out);
StepInfo InfoFromWire(const v1::Info& info);

// Recorded episodes (matrices row-major on the wire; acted_by, T or none,
// as repeated bool). FromWire throws InvalidArgument when the array lengths
// do not fit the dimensions.
void TrajectoryToWire(const Trajectory& t, v1::Episode* out);
Trajectory TrajectoryFromWire(const v1::Episode& e, int obs_dim, int act_dim, int state_dim);

// Errors.
v1::Error::Code ErrorCodeToWire(ErrorCode code);
ErrorCode ErrorCodeFromWire(v1::Error::Code code);

}  // namespace demogym

#endif  // DEMOGYM_PROTO_MESSAGE_CONVERSION_H_
