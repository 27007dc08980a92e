// A client of an installed demogym (tests/packaging/package_check.py):
//   consumer ENDPOINT
// makes CartPoleSwingUp-v0 on the demogym-server at ENDPOINT, resets and
// steps it, and exits 0 when the observations have the spec's size (4).
#include <Eigen/Core>
#include <cstdio>
#include <exception>

#include "clients/cpp/client.h"
#include "clients/cpp/demonstrations.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: consumer ENDPOINT\n");
    return 2;
  }
  try {
    demogym::ClientConfig config;
    config.timeout_s = 10.0;  // a loaded machine
    demogym::Client client(argv[1], config);
    std::printf("%s\n", client.Ping().c_str());
    demogym::RemoteEnv env(&client, "CartPoleSwingUp-v0");
    const demogym::RemoteEnv::ResetResult first = env.Reset(7);
    const demogym::RemoteEnv::StepResult next = env.Step(Eigen::VectorXd::Zero(env.act_dim()));
    std::printf("obs_dim %d reset %d step %d\n", env.obs_dim(), static_cast<int>(first.obs.size()),
                static_cast<int>(next.obs.size()));
    const bool sized = env.obs_dim() == 4 && first.obs.size() == 4 && next.obs.size() == 4;
    return sized ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 1;
  }
}
