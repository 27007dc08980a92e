// An env or teacher option the server refuses is bad usage: exit status 2,
// the server's message and where the help is (docs/design.md §9), as for a
// malformed flag; other server errors stay failures (exit status 1).
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "tests/cli/cli_runner.h"

namespace demogym {
namespace {

TEST(CliOptionErrorTest, BadEnvOrTeacherOptionExits2) {
  const std::string out = TempPath("option_error");
  const std::string base =
      "collect CartPoleSwingUp-v0 --teacher bangbang-pd --episodes 1 --duration 0.05 --out " + out;
  CliResult r = RunCli(base + " --option nosuch=1");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("INVALID_ARGUMENT"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("unknown option 'nosuch'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("see 'demogym collect --help'"), std::string::npos) << r.err;

  r = RunCli(base + " --teacher-option kp=abc");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("option 'kp'"), std::string::npos) << r.err;

  r = RunCli(base + " --option cart_mass=-1 --json");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("option 'cart_mass'"), std::string::npos) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["error"]["code"], "INVALID_ARGUMENT") << r.out;
  EXPECT_FALSE(std::filesystem::exists(out));

  // a teacher for another env is not an option error: still a failure
  r = RunCli("collect CartPoleSwingUp-v0 --teacher energy-lqr --episodes 1 --duration 0.05 --out " +
             out);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  std::filesystem::remove_all(out);
}

}  // namespace
}  // namespace demogym
