// A real server on tcp://127.0.0.1:* in this process and a client of it,
// for the experiments' pipeline tests.
#ifndef DEMOGYM_TESTS_EXPERIMENTS_EXPERIMENT_FIXTURE_H_
#define DEMOGYM_TESTS_EXPERIMENTS_EXPERIMENT_FIXTURE_H_

#include <gtest/gtest.h>

#include <memory>

#include "clients/cpp/client.h"
#include "envs/common/registry.h"
#include "server/server.h"

namespace demogym {

class ExperimentFixture : public ::testing::Test {
 protected:
  void SetUp() override {
    ServerConfig config;
    config.bind = "tcp://127.0.0.1:*";
    config.log = false;
    server_ = std::make_unique<Server>(config, BuiltinEnvs());
    server_->Start();
    client_ = std::make_unique<Client>(server_->endpoint());
  }
  void TearDown() override {
    client_.reset();
    server_->Stop();
  }

  std::unique_ptr<Server> server_;
  std::unique_ptr<Client> client_;
};

}  // namespace demogym

#endif  // DEMOGYM_TESTS_EXPERIMENTS_EXPERIMENT_FIXTURE_H_
