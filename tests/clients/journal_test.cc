// The collection journal (clients/cpp/demonstrations.h): one file per
// episode, requests of at most the server's threads episodes, and a job
// resumed after its last complete episode equal to an uninterrupted one.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "clients/cpp/demonstrations.h"
#include "envs/common/registry.h"
#include "server/server.h"
#include "tests/clients/loopback_server.h"

namespace demogym {
namespace {

namespace fs = std::filesystem;

class JournalTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ServerConfig config;
    config.threads = 2;
    server_ = StartLoopbackServer(config);
    client_ = std::make_unique<Client>(server_->endpoint());
    journal_ =
        (fs::temp_directory_path() / ("demogym_journal_test_" + std::to_string(getpid()))).string();
    fs::remove_all(journal_);
  }
  void TearDown() override { fs::remove_all(journal_); }

  static DemonstrationJob Job() {
    DemonstrationJob job;
    job.env_id = "CartPoleSwingUp-v0";
    job.options = {{"sensor_noise_deg", 1.0}, {"actuator_noise_power", 0.1}};
    job.teacher_id = "bangbang-pd";
    job.episodes = 5;
    job.seed = 40;
    job.duration_s = 1.0;
    job.init = "random";
    job.progress = false;
    return job;
  }

  static std::string EpisodeFile(int k) {
    char name[32];
    std::snprintf(name, sizeof(name), "episode-%08d.pb", k);
    return name;
  }

  static void ExpectSameEpisodes(const Demonstrations& a, const Demonstrations& b) {
    ASSERT_EQ(a.episodes.size(), b.episodes.size());
    for (size_t k = 0; k < a.episodes.size(); ++k) {
      EXPECT_EQ(a.episodes[k].seed, b.episodes[k].seed) << k;
      EXPECT_EQ(a.episodes[k].initial_state, b.episodes[k].initial_state) << k;
      EXPECT_EQ(a.episodes[k].observations, b.episodes[k].observations) << k;
      EXPECT_EQ(a.episodes[k].actions, b.episodes[k].actions) << k;
      EXPECT_EQ(a.episodes[k].controller_actions, b.episodes[k].controller_actions) << k;
      EXPECT_EQ(a.episodes[k].rewards, b.episodes[k].rewards) << k;
      EXPECT_EQ(a.episodes[k].states, b.episodes[k].states) << k;
    }
  }

  std::unique_ptr<Server> server_;
  std::unique_ptr<Client> client_;
  std::string journal_;
};

TEST_F(JournalTest, OneFilePerEpisodeInRequestsOfTheServersThreads) {
  DemonstrationJob job = Job();
  job.journal_dir = journal_;
  job.progress = true;
  ::testing::internal::CaptureStderr();
  const Demonstrations d = CollectDemonstrations(client_.get(), job);
  const std::string progress = ::testing::internal::GetCapturedStderr();
  ASSERT_EQ(d.episodes.size(), 5u);
  EXPECT_EQ(d.resumed_episodes, 0);
  // 2 threads: requests of 2, 2 and 1 episodes
  for (const char* line :
       {"demonstrate: 2/5 episodes", "demonstrate: 4/5 episodes", "demonstrate: 5/5 episodes"}) {
    EXPECT_NE(progress.find(line), std::string::npos) << progress;
  }
  EXPECT_EQ(progress.find("demonstrate: 3/5"), std::string::npos) << progress;
  EXPECT_TRUE(fs::exists(fs::path(journal_) / "job.pb"));
  for (int k = 0; k < 5; ++k) EXPECT_TRUE(fs::exists(fs::path(journal_) / EpisodeFile(k))) << k;
  EXPECT_FALSE(fs::exists(fs::path(journal_) / EpisodeFile(5)));
}

TEST_F(JournalTest, ResumesAfterTheLastCompleteEpisodeToTheSameEpisodes) {
  // the reference: one request, no journal
  DemonstrationJob job = Job();
  job.episodes_per_request = 5;
  const Demonstrations reference = CollectDemonstrations(client_.get(), job);
  ASSERT_EQ(reference.episodes.size(), 5u);

  job.episodes_per_request = 0;
  job.journal_dir = journal_;
  ExpectSameEpisodes(CollectDemonstrations(client_.get(), job), reference);

  // a kill after episode 2 (episodes 3 and 4 never written, an interrupted
  // write left behind): resumes after 3 episodes
  fs::remove(fs::path(journal_) / EpisodeFile(3));
  fs::remove(fs::path(journal_) / EpisodeFile(4));
  {
    std::FILE* f = std::fopen((fs::path(journal_) / (EpisodeFile(3) + ".tmp.123")).c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs("half", f);
    std::fclose(f);
  }
  Demonstrations resumed = CollectDemonstrations(client_.get(), job);
  EXPECT_EQ(resumed.resumed_episodes, 3);
  ExpectSameEpisodes(resumed, reference);
  EXPECT_FALSE(fs::exists(fs::path(journal_) / (EpisodeFile(3) + ".tmp.123")));

  // a gap: the episodes after it run again
  fs::remove(fs::path(journal_) / EpisodeFile(1));
  resumed = CollectDemonstrations(client_.get(), job);
  EXPECT_EQ(resumed.resumed_episodes, 1);
  ExpectSameEpisodes(resumed, reference);

  // a damaged episode file counts as missing
  {
    std::FILE* f = std::fopen((fs::path(journal_) / EpisodeFile(2)).c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs("not a reply", f);
    std::fclose(f);
  }
  resumed = CollectDemonstrations(client_.get(), job);
  EXPECT_EQ(resumed.resumed_episodes, 2);
  ExpectSameEpisodes(resumed, reference);

  // another job (another seed) does not reuse it
  job.seed = 41;
  resumed = CollectDemonstrations(client_.get(), job);
  EXPECT_EQ(resumed.resumed_episodes, 0);
  EXPECT_EQ(resumed.episodes[0].seed, 41u);
}

// The journal starts with the server's first reply: a job the server
// refuses leaves none, and leaves another job's journal as it was; the
// next accepted job then replaces that one, saying so.
TEST_F(JournalTest, RefusedJobLeavesNoJournal) {
  DemonstrationJob job = Job();
  job.journal_dir = journal_;
  job.teacher_id = "energy-lqr";  // drives CartPoleSwingUpHome-v0
  EXPECT_THROW(CollectDemonstrations(client_.get(), job), Error);
  EXPECT_FALSE(fs::exists(journal_));
  job = Job();
  job.journal_dir = journal_;
  job.options["sensor_noise_deg"] = -3.0;
  EXPECT_THROW(CollectDemonstrations(client_.get(), job), Error);
  EXPECT_FALSE(fs::exists(journal_));

  // another job's journal survives a refused job
  job = Job();
  job.journal_dir = journal_;
  job.seed = 7;
  job.episodes = 1;
  ASSERT_EQ(CollectDemonstrations(client_.get(), job).episodes.size(), 1u);
  const std::string other_job = (fs::path(journal_) / "job.pb").string();
  const auto before = fs::last_write_time(other_job);
  job = Job();
  job.journal_dir = journal_;
  job.teacher_id = "energy-lqr";
  EXPECT_THROW(CollectDemonstrations(client_.get(), job), Error);
  EXPECT_EQ(fs::last_write_time(other_job), before);
  EXPECT_TRUE(fs::exists(fs::path(journal_) / EpisodeFile(0)));
  // an accepted job replaces it, with a note
  job = Job();
  job.journal_dir = journal_;
  job.progress = true;
  ::testing::internal::CaptureStderr();
  const Demonstrations d = CollectDemonstrations(client_.get(), job);
  const std::string progress = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(d.resumed_episodes, 0);
  EXPECT_NE(progress.find("is the journal of another job; starting over"), std::string::npos)
      << progress;
  EXPECT_TRUE(fs::exists(fs::path(journal_) / EpisodeFile(4)));
}

}  // namespace
}  // namespace demogym
