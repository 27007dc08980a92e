// Round trips of the wire conversions (proto/message_conversion.h).
#include "proto/message_conversion.h"

#include <gtest/gtest.h>

#include "envs/common/registry.h"

namespace demogym {
namespace {

TEST(MessageConversionTest, OptionValuesRoundTrip) {
  const std::vector<OptionValue> values = {2.5, std::string("pi"), std::vector<double>{1, 2, 3},
                                           true, std::vector<double>{}};
  for (const OptionValue& value : values) {
    v1::OptionValue wire;
    OptionValueToWire(value, &wire);
    EXPECT_EQ(OptionValueFromWire(wire), value) << FormatOptionValue(value);
  }
  // an empty list is still a list
  v1::OptionValue empty_list;
  OptionValueToWire(std::vector<double>{}, &empty_list);
  EXPECT_EQ(empty_list.kind_case(), v1::OptionValue::kList);
}

TEST(MessageConversionTest, UnsetOptionValueIsInvalidArgument) {
  try {
    OptionValueFromWire(v1::OptionValue());
    FAIL() << "no exception";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
  }
  google::protobuf::Map<std::string, v1::OptionValue> options;
  options["sensor_noise_deg"];  // present, no value
  try {
    OptionsFromWire(options);
    FAIL() << "no exception";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("sensor_noise_deg"), std::string::npos) << e.what();
  }
}

TEST(MessageConversionTest, OptionsRoundTrip) {
  const Options options = {{"a", 1.0}, {"b", std::string("x")}, {"c", false}};
  google::protobuf::Map<std::string, v1::OptionValue> wire;
  OptionsToWire(options, &wire);
  EXPECT_EQ(OptionsFromWire(wire), options);
}

TEST(MessageConversionTest, EnvSpecRoundTrip) {
  for (const EnvSpec& spec : BuiltinEnvs().specs()) {
    v1::EnvSpec wire;
    EnvSpecToWire(spec, &wire);
    ASSERT_EQ(wire.observation_space().shape_size(), 1);
    EXPECT_EQ(static_cast<int>(wire.observation_space().shape(0)), spec.observation_space.dim());
    EXPECT_EQ(wire.action_space().type(), "Box");
    EXPECT_EQ(wire.action_space().dtype(), "float64");
    const EnvSpec back = EnvSpecFromWire(wire);
    EXPECT_EQ(back.id, spec.id);
    EXPECT_EQ(back.description, spec.description);
    EXPECT_EQ(back.source, spec.source);
    EXPECT_EQ(back.observation_space.low, spec.observation_space.low);
    EXPECT_EQ(back.observation_space.high, spec.observation_space.high);
    EXPECT_EQ(back.observation_space.names, spec.observation_space.names);
    EXPECT_EQ(back.observation_space.units, spec.observation_space.units);
    EXPECT_EQ(back.action_space.low, spec.action_space.low);
    EXPECT_EQ(back.action_space.high, spec.action_space.high);
    EXPECT_EQ(back.dt, spec.dt);
    EXPECT_EQ(back.max_episode_steps, spec.max_episode_steps);
    EXPECT_EQ(back.state_dim, spec.state_dim);
    EXPECT_EQ(back.state_names, spec.state_names);
    EXPECT_EQ(back.teachers, spec.teachers);
    EXPECT_EQ(back.tasks, spec.tasks);
    ASSERT_EQ(back.options.size(), spec.options.size());
    for (size_t i = 0; i < spec.options.size(); ++i) {
      EXPECT_EQ(back.options[i].name, spec.options[i].name);
      EXPECT_EQ(back.options[i].default_value, spec.options[i].default_value);
      EXPECT_EQ(back.options[i].description, spec.options[i].description);
    }
  }
}

TEST(MessageConversionTest, MismatchedSpaceIsInvalidArgument) {
  v1::Space space;
  space.add_shape(2);
  space.add_low(0);
  space.add_high(1);
  EXPECT_THROW(SpaceFromWire(space), Error);
}

TEST(MessageConversionTest, InfoRoundTripReusesMessage) {
  StepInfo info;
  info.action_clipped = true;
  info.has_success = true;
  info.success = true;
  info.autoreset = true;
  info.episode_seed = 1234567890123ull;
  info.elapsed_steps = 17;
  info.state = Eigen::Vector4d(1, 2, 3, 4);
  info.applied_action = Eigen::VectorXd::Constant(1, -20);
  v1::Info wire;
  InfoToWire(info, &wire);
  StepInfo back = InfoFromWire(wire);
  EXPECT_EQ(back.action_clipped, true);
  EXPECT_EQ(back.has_success, true);
  EXPECT_EQ(back.success, true);
  EXPECT_EQ(back.autoreset, true);
  EXPECT_EQ(back.episode_seed, info.episode_seed);
  EXPECT_EQ(back.elapsed_steps, 17);
  EXPECT_EQ(back.state, info.state);
  EXPECT_EQ(back.applied_action, info.applied_action);

  // writing a second info over the first leaves nothing of the first
  StepInfo second;
  second.state = Eigen::Vector4d(5, 6, 7, 8);
  second.applied_action = Eigen::VectorXd::Constant(1, 0.5);
  InfoToWire(second, &wire);
  back = InfoFromWire(wire);
  EXPECT_FALSE(back.action_clipped);
  EXPECT_FALSE(back.autoreset);
  EXPECT_EQ(back.episode_seed, 0u);
  EXPECT_EQ(back.state, second.state);
  EXPECT_EQ(back.applied_action, second.applied_action);
}

TEST(MessageConversionTest, ErrorCodesMapOneToOne) {
  for (ErrorCode code :
       {ErrorCode::kOk, ErrorCode::kInvalidArgument, ErrorCode::kNotFound,
        ErrorCode::kResourceExhausted, ErrorCode::kFailedPrecondition, ErrorCode::kInternal}) {
    EXPECT_EQ(static_cast<int>(ErrorCodeToWire(code)), static_cast<int>(code));
    EXPECT_EQ(ErrorCodeFromWire(ErrorCodeToWire(code)), code);
    EXPECT_EQ(v1::Error::Code_Name(ErrorCodeToWire(code)), ErrorCodeName(code));
  }
}

}  // namespace
}  // namespace demogym
