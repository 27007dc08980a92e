// The seed sweep (experiments/seed_sweep.h): "k/n" parsing, the summary of
// five seeds against hand values, the table's lines, and the sweep itself
// with a stand-in pipeline (seeds apart by kSeedStride, one directory each,
// summary.json; identification experiments and rows without fractions
// refused).
#include "experiments/seed_sweep.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/status.h"

namespace demogym {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

// furuta-bc's grid36 over seeds 0-4 and some random:100,7 counts
std::vector<json> FiveRows() {
  const char* grid[] = {"35/36", "34/36", "33/36", "31/36", "33/36"};
  const char* random[] = {"90/100", "97/100", "88/100", "95/100", "91/100"};
  std::vector<json> rows;
  for (int i = 0; i < 5; ++i) rows.push_back({{"grid36", grid[i]}, {"random:100,7", random[i]}});
  return rows;
}

TEST(SeedSweepTest, ParsesFractions) {
  const SuccessFraction f = ParseSuccessFraction("35/36");
  EXPECT_EQ(f.successes, 35);
  EXPECT_EQ(f.episodes, 36);
  EXPECT_EQ(ParseSuccessFraction("0/100").successes, 0);
  EXPECT_EQ(ParseSuccessFraction("36/36").successes, 36);
}

TEST(SeedSweepTest, MalformedFractionsAreInvalidArguments) {
  for (const char* text : {"", "35", "35/", "/36", "a/36", "35/3x", " 3/36", "3/36 ", "-1/36",
                           "+3/36", "3.5/36", "37/36", "0/0", "1/2/3", "99999999999/1"}) {
    try {
      ParseSuccessFraction(text);
      ADD_FAILURE() << "'" << text << "' parsed";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument) << text;
      EXPECT_NE(std::string(e.what()).find("'" + std::string(text) + "'"), std::string::npos)
          << e.what();
    }
  }
}

TEST(SeedSweepTest, SummaryOfFiveSeedsMatchesHandValues) {
  const std::vector<ProtocolSummary> s = SummariseSeeds(FiveRows(), {"grid36", "random:100,7"});
  ASSERT_EQ(s.size(), 2u);
  const ProtocolSummary& g = s[0];
  EXPECT_EQ(g.protocol, "grid36");
  ASSERT_EQ(g.per_seed.size(), 5u);
  EXPECT_EQ(g.per_seed[3].successes, 31);
  EXPECT_EQ(g.median, 33);  // sorted 31 33 33 34 35
  EXPECT_EQ(g.min, 31);
  EXPECT_EQ(g.max, 35);
  // trim_mean(x, 0.25) of 5: floor(5/4) = 1 dropped at each end, (33+33+34)/3
  EXPECT_NEAR(g.iqm, 100.0 / 3.0, 1e-12);
  EXPECT_EQ(g.pooled_successes, 166);
  EXPECT_EQ(g.pooled_episodes, 180);
  // Wilson by hand: p = 166/180, z^2 = 3.841459, d = 1 + z^2/180 = 1.021341,
  // centre = (p + z^2/360)/d = 0.913400, half = z/d sqrt(p(1-p)/180 +
  // z^2/(4 180^2)) = 0.039707
  EXPECT_NEAR(g.wilson95.low, 0.873693, 1e-5);
  EXPECT_NEAR(g.wilson95.high, 0.953107, 1e-5);

  const ProtocolSummary& r = s[1];
  EXPECT_EQ(r.median, 91);  // 88 90 91 95 97
  EXPECT_EQ(r.min, 88);
  EXPECT_EQ(r.max, 97);
  EXPECT_NEAR(r.iqm, (90.0 + 91 + 95) / 3, 1e-12);
  EXPECT_EQ(r.pooled_successes, 461);
  EXPECT_EQ(r.pooled_episodes, 500);

  EXPECT_EQ(SummaryLine(g),
            "grid36: median 33 [31\u201335], IQM 33.33, Wilson 95 % [0.874, 0.953] over 5 seeds "
            "(pooled 166/180)");
  const json j = SummaryToJson(g);
  EXPECT_EQ(j["successes"], json({35, 34, 33, 31, 33}));
  EXPECT_EQ(j["episodes"], json({36, 36, 36, 36, 36}));
  EXPECT_EQ(j["median"], 33.0);
  EXPECT_EQ(j["pooled"], "166/180");
  EXPECT_NEAR(j["iqm"].get<double>(), 33.333333, 1e-6);
  EXPECT_DOUBLE_EQ(j["wilson95"][0].get<double>(), g.wilson95.low);
  EXPECT_DOUBLE_EQ(j["wilson95"][1].get<double>(), g.wilson95.high);
}

TEST(SeedSweepTest, EvenSeedCountsTakeTheMiddleTwo) {
  const std::vector<json> rows = {{{"grid36", "0/36"}}, {{"grid36", "1/36"}}};
  const ProtocolSummary s = SummariseSeeds(rows, {"grid36"}).at(0);
  EXPECT_EQ(s.median, 0.5);
  EXPECT_EQ(s.iqm, 0.5);  // n < 4: the plain mean
  EXPECT_EQ(SummaryLine(s),
            "grid36: median 0.5 [0\u20131], IQM 0.50, Wilson 95 % [0.002, 0.075] over 2 seeds "
            "(pooled 1/72)");
}

TEST(SeedSweepTest, RowsWithoutFractionsAreRefusedNamingTheRow) {
  EXPECT_THROW(SummariseSeeds({}, {"grid36"}), Error);
  std::vector<json> rows = FiveRows();
  rows[2].erase("random:100,7");
  try {
    SummariseSeeds(rows, {"grid36", "random:100,7"});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("row 2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("random:100,7"), std::string::npos) << e.what();
  }
  rows = FiveRows();
  rows[1]["grid36"] = 34;  // a number, not "k/n"
  EXPECT_THROW(SummariseSeeds(rows, {"grid36"}), Error);
  rows[1]["grid36"] = "34 of 36";
  try {
    SummariseSeeds(rows, {"grid36"});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("row 1, grid36: '34 of 36'"), std::string::npos)
        << e.what();
  }
}

TEST(SeedSweepTest, TableHasOneLinePerSeedThenTheSummaries) {
  std::vector<SeedRun> runs;
  const std::vector<json> rows = FiveRows();
  for (int i = 0; i < 5; ++i) {
    json row = rows[i];
    row["final_mse"] = 0.05;
    row["train_seconds_per_restart"] = 1.25;
    runs.push_back({static_cast<uint64_t>(i) * kSeedStride, "out", 10.0 + i, {{"row", row}}});
  }
  const std::string table = FormatSeedTable(runs, SummariseSeeds(rows, {"grid36", "random:100,7"}));
  EXPECT_EQ(table.rfind("| seed | grid36 | random:100,7 | final MSE | train s per restart | "
                        "seconds |\n",
                        0),
            0u)
      << table;
  EXPECT_NE(table.find("\n| 3000 | 31/36 | 95/100 | 0.05 | 1.25 | 13.0 |\n"), std::string::npos)
      << table;
  EXPECT_NE(table.find("\ngrid36: median 33 [31\u201335], IQM 33.33"), std::string::npos);
  EXPECT_NE(table.find("\nrandom:100,7: median 91 [88\u201397], IQM 92.00"), std::string::npos);
  size_t lines = 0;
  for (char c : table) lines += c == '\n';
  EXPECT_EQ(lines, 1u + 5u + 2u);
}

// A stand-in imitation experiment: its row's grid36 is (seed / stride) / 36,
// each run recorded.
Experiment FakeExperiment(std::vector<uint64_t>* seeds_run, bool with_fractions = true) {
  Experiment e;
  e.name = "fake";
  e.source = "test";
  e.summary = "a stand-in";
  e.pipeline = [seeds_run, with_fractions](Client*, const Experiment&, const ExperimentRun& run,
                                           const std::string& out_dir) {
    seeds_run->push_back(run.seed);
    std::ofstream(out_dir + "/results.json") << "{}\n";
    json row = {{"experiment", "fake"}};
    if (with_fractions) {
      row["grid36"] = std::to_string(run.seed / kSeedStride) + "/36";
      row["random:100,7"] = "50/100";
    }
    return json{{"kind", "imitation"}, {"row", row}};
  };
  return e;
}

std::string TempDir(const std::string& name) {
  return (fs::temp_directory_path() / ("demogym_seed_sweep_" + std::to_string(getpid()) + name))
      .string();
}

TEST(SeedSweepTest, SweepRunsSeedsApartEachInItsDirAndWritesSummaryJson) {
  std::vector<uint64_t> seeds_run;
  const std::string out = TempDir("sweep");
  fs::remove_all(out);
  ExperimentRun run;
  run.seed = 7;
  run.progress = false;
  const SeedSweep sweep = RunSeedSweep(nullptr, FakeExperiment(&seeds_run), run, 3, out);
  EXPECT_EQ(seeds_run, (std::vector<uint64_t>{7, 1007, 2007}));
  for (const char* dir : {"/seed_7", "/seed_1007", "/seed_2007"}) {
    EXPECT_TRUE(fs::exists(out + dir + "/results.json")) << dir;
  }
  const json& doc = sweep.document;
  EXPECT_EQ(doc["experiment"], "fake");
  EXPECT_EQ(doc["kind"], "imitation");
  EXPECT_EQ(doc["seeds"], json({7, 1007, 2007}));
  EXPECT_EQ(doc["protocols"], json({"grid36", "random:100,7"}));
  ASSERT_EQ(doc["runs"].size(), 3u);
  EXPECT_EQ(doc["runs"][1]["seed"], 1007);
  EXPECT_EQ(doc["runs"][1]["out"], out + "/seed_1007");
  EXPECT_EQ(doc["runs"][1]["row"]["grid36"], "1/36");
  EXPECT_EQ(doc["summary"]["grid36"]["successes"], json({0, 1, 2}));
  EXPECT_EQ(doc["summary"]["grid36"]["pooled"], "3/108");
  EXPECT_EQ(doc["summary"]["random:100,7"]["median"], 50.0);
  std::ifstream file(out + "/summary.json");
  std::stringstream text;
  text << file.rdbuf();
  EXPECT_EQ(json::parse(text.str()), doc);
  fs::remove_all(out);
}

TEST(SeedSweepTest, IdentificationNoSeedsAndRowsWithoutFractionsAreRefused) {
  std::vector<uint64_t> seeds_run;
  const std::string out = TempDir("refused");
  ExperimentRun run;
  run.progress = false;
  Experiment identification = FakeExperiment(&seeds_run);
  identification.kind = ExperimentKind::kIdentification;
  EXPECT_THROW(RunSeedSweep(nullptr, identification, run, 2, out), Error);
  EXPECT_THROW(RunSeedSweep(nullptr, FakeExperiment(&seeds_run), run, 0, out), Error);
  EXPECT_TRUE(seeds_run.empty());
  // a kind whose row has no fractions fails after its first seed
  EXPECT_THROW(RunSeedSweep(nullptr, FakeExperiment(&seeds_run, false), run, 3, out), Error);
  EXPECT_EQ(seeds_run.size(), 1u);
  EXPECT_FALSE(fs::exists(out + "/summary.json"));
  fs::remove_all(out);
}

}  // namespace
}  // namespace demogym
