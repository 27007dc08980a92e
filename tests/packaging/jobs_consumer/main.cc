// A user of the installed jobs library (tests/packaging/package_check.py):
//   jobs_consumer ENDPOINT
// asks the demogym-server at ENDPOINT for the length of two protocols'
// episode lists through clients/cpp/demonstrations.h and prints them; exits 0
// when they are grid36's 36 and random:5,1's 5.
#include <cstdio>
#include <exception>

#include "clients/cpp/client.h"
#include "clients/cpp/demonstrations.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: jobs_consumer ENDPOINT\n");
    return 2;
  }
  try {
    demogym::ClientConfig config;
    config.timeout_s = 10.0;  // a loaded machine
    demogym::Client client(argv[1], config);
    const int grid = demogym::ProtocolEpisodesOnServer(&client, "CartPoleSwingUp-v0", "grid36");
    const int random = demogym::ProtocolEpisodesOnServer(&client, "CartPoleSwingUp-v0", "random:5,1");
    std::printf("grid36 %d random:5,1 %d\n", grid, random);
    return grid == 36 && random == 5 ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "jobs_consumer: %s\n", e.what());
    return 1;
  }
}
