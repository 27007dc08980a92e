// The benchmark's results archive and the comparison against baselines
// (experiments/benchmark/archive.h), against an in-process server: a tiny
// suite's run packed to the same bytes twice, unpacked to a directory whose
// summary.json has the same bytes as the run's (robustness outcomes kept),
// bad runs refused; a run of a learner the suite does not know compared with
// the archive; and one cell of the shipped imitation-v1 baseline rerun to
// the archived outcomes bit for bit.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>

#include "core/status.h"
#include "experiments/benchmark/archive.h"
#include "experiments/benchmark/benchmark.h"
#include "experiments/benchmark/cell.h"
#include "experiments/benchmark/suite.h"
#include "experiments/results_file.h"
#include "tests/experiments/experiment_fixture.h"
#include "tests/experiments/tiny_suite.h"

namespace demogym {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The tiny suite (tests/experiments/tiny_suite.h) with bc and dart only and
// a second budget (runs use the first).
json ArchiveSuite() {
  json doc = TinySuite();
  doc["learners"] = {doc["learners"][0], doc["learners"][1]};
  doc["tasks"][0]["budgets"] = {250, 400};
  return doc;
}

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

json ReadJsonFile(const fs::path& path) { return json::parse(ReadText(path)); }

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

class BenchmarkArchiveTest : public ExperimentFixture {
 protected:
  void SetUp() override {
    ExperimentFixture::SetUp();
    dir_ = fs::temp_directory_path() / ("demogym-archive-test-" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    fs::remove_all(dir_);
    ExperimentFixture::TearDown();
  }
  // The tiny suite's bc and dart, budget index 0, 2 seeds, into dir_/run.
  fs::path RunTiny() {
    const BenchmarkSuite suite = ParseSuite(ArchiveSuite(), "tiny");
    BenchmarkSelection selection;
    selection.budget_indices = {0};
    BenchmarkRunOptions options;
    options.progress = false;
    options.command_line = "test";
    const fs::path run = dir_ / "run";
    RunBenchmark(client_.get(), suite, selection, options, run.string());
    return run;
  }
  fs::path dir_;
};

TEST_F(BenchmarkArchiveTest, AnUnpackedArchiveHasTheRunsSummaryBytes) {
  const fs::path run = RunTiny();
  // a robustness file in the schema's shape beside one run: its outcomes go
  // through the archive too
  const fs::path cell = run / "runs/cartpole-swingup/bc/b250/seed_1000";
  json step = ReadJsonFile(cell / "run.json")["evaluations"]["grid36"];
  step["value"] = 0.15;
  const json robustness = {
      {"task", "cartpole-swingup"},
      {"learner", "bc"},
      {"budget", 250},
      {"seed", 1000},
      {"protocol", "grid36"},
      {"axes",
       {{{"name", "pole-mass"}, {"option", "pole_mass"}, {"values", {0.15}}, {"steps", {step}}}}}};
  WriteResults((cell / "robustness.json").string(), robustness);

  const std::string bytes = PackBenchmarkArchive(run.string());
  EXPECT_EQ(PackBenchmarkArchive(run.string()), bytes);
  const json archive = ParseBenchmarkArchive(bytes, "test");
  ASSERT_EQ(archive["cells"].size(), 4u);
  // compact: one character per episode, the steps as numbers
  const json& first = archive["cells"][0]["protocols"]["grid36"];
  const json episodes = ReadJsonFile(
      run /
      "runs/cartpole-swingup/bc/b250/seed_0/run.json")["evaluations"]["grid36"]["per_episode"];
  ASSERT_EQ(first["outcomes"].get<std::string>().size(), 36u);
  for (int i = 0; i < 36; ++i) {
    EXPECT_EQ(first["outcomes"].get<std::string>()[i] == '1', episodes[i]["success"].get<bool>());
    EXPECT_EQ(first["steps"][i], episodes[i]["steps"]);
  }
  EXPECT_LT(bytes.size(), 6000u);

  const fs::path unpacked = dir_ / "unpacked";
  UnpackBenchmarkArchive(archive, unpacked.string());
  const json summary = BenchmarkSummary(unpacked.string());
  EXPECT_EQ(FormatResults(summary) + "\n", ReadText(run / "summary.json"));
  // the robustness outcomes back, episode by episode
  const json back =
      ReadJsonFile(unpacked / "runs/cartpole-swingup/bc/b250/seed_1000" / "robustness.json");
  const json& back_step = back["axes"][0]["steps"][0];
  EXPECT_EQ(back_step["value"], 0.15);
  EXPECT_EQ(back_step["successes"], step["successes"]);
  for (int i = 0; i < 36; ++i) {
    EXPECT_EQ(back_step["per_episode"][i]["success"], step["per_episode"][i]["success"]);
    EXPECT_EQ(back_step["per_episode"][i]["steps"], step["per_episode"][i]["steps"]);
  }
  // and packed again: the same bytes
  EXPECT_EQ(PackBenchmarkArchive(unpacked.string()), bytes);
  // each cell records the recipe it ran with, as a run does, so a run of the
  // same suite into the unpacked DIR keeps every cell
  const fs::path unpacked_cell = unpacked / "runs/cartpole-swingup/dart/b250/seed_0/run.json";
  const json ran = ReadJsonFile(run / "runs/cartpole-swingup/dart/b250/seed_0/run.json");
  const json back_run = ReadJsonFile(unpacked_cell);
  EXPECT_EQ(back_run["learner_kind"], ran["learner_kind"]);
  EXPECT_EQ(back_run["parameters"], ran["parameters"]);
  const std::string unpacked_bytes = ReadText(unpacked_cell);
  BenchmarkSelection same;
  same.budget_indices = {0};
  BenchmarkRunOptions resume;
  resume.progress = false;
  RunBenchmark(client_.get(), ParseSuite(ArchiveSuite(), "tiny"), same, resume, unpacked.string());
  EXPECT_EQ(ReadText(unpacked_cell), unpacked_bytes);

  // a run.json whose count disagrees with its episodes is refused, naming it
  json bad = ReadJsonFile(run / "runs/cartpole-swingup/dart/b250/seed_0/run.json");
  bad["evaluations"]["grid36"]["successes"] =
      bad["evaluations"]["grid36"]["successes"].get<int>() + 1;
  WriteResults((run / "runs/cartpole-swingup/dart/b250/seed_0/run.json").string(), bad);
  EXPECT_NE(ErrorOf([&] { PackBenchmarkArchive(run.string()); }).find("disagree"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              PackBenchmarkArchive((dir_ / "none").string());
            }).find("is not a benchmark run"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              ParseBenchmarkArchive(R"({"format": "x"})", "f.json");
            }).find("not a benchmark archive"),
            std::string::npos);
}

TEST_F(BenchmarkArchiveTest, CompareAUsersLearnerWithTheBaselineArchive) {
  const fs::path run = RunTiny();
  const json archive = ParseBenchmarkArchive(PackBenchmarkArchive(run.string()), "tiny");
  // a user's run of a learner the suite does not know ("mine"), its run.json
  // files those of bc (as the Python benchmark writes them), and of "bc"
  const fs::path user = dir_ / "user";
  json manifest = ReadJsonFile(run / "benchmark.json");
  manifest["selection"]["learners"] = {"mine", "bc"};
  fs::create_directories(user);
  for (const char* learner : {"mine", "bc"}) {
    fs::create_directories(user / "runs/cartpole-swingup" / learner);
    fs::copy(run / "runs/cartpole-swingup/bc", user / "runs/cartpole-swingup" / learner,
             fs::copy_options::recursive);
  }
  WriteResults((user / "benchmark.json").string(), manifest);

  const fs::path out = dir_ / "compare";
  const json summary = CompareWithBaseline(user.string(), archive, out.string(), "test");
  EXPECT_EQ(summary["selection"]["learners"], json({"bc", "dart", "mine", "bc-user"}));
  std::map<std::string, json> cells;
  for (const json& c : summary["cells"]) cells[c["learner"]] = c["protocols"]["grid36"];
  EXPECT_EQ(cells["mine"]["successes"], cells["bc"]["successes"]);
  EXPECT_EQ(cells["bc-user"]["successes"], cells["bc"]["successes"]);
  bool found = false;
  for (const json& p : summary["probability_of_improvement"]) {
    if (p["x"] == "mine" && p["y"] == "bc") {
      EXPECT_EQ(p["point"].get<double>(), 0.5);  // the same outcomes: ties
      found = true;
    }
  }
  EXPECT_TRUE(found);
  const std::string md = ReadText(out / "summary.md");
  EXPECT_NE(md.find("## Against the shipped baselines (tiny version 0.1"), std::string::npos);
  EXPECT_NE(md.find("| mine | dart | 0 |"), std::string::npos) << md;
  EXPECT_EQ(md.find("| dart | mine | 0 |"), std::string::npos);  // baselines not as rows
  // the same comparison again into the same folder: the same summary
  EXPECT_EQ(CompareWithBaseline(user.string(), archive, out.string(), "test"), summary);

  // errors that name the problem
  EXPECT_NE(ErrorOf([&] {
              CompareWithBaseline(dir_.string(), archive, out.string(), "");
            }).find("is not a benchmark run"),
            std::string::npos);
  const auto with = [&](const std::function<void(json&)>& change) {
    json m = manifest;
    change(m);
    WriteResults((user / "benchmark.json").string(), m);
    return ErrorOf([&] { CompareWithBaseline(user.string(), archive, out.string(), ""); });
  };
  EXPECT_NE(with([](json& m) {
              m["selection"]["tasks"] = {"cartpole-swingup", "furuta"};
            }).find("has no task 'furuta'"),
            std::string::npos);
  EXPECT_NE(with([](json& m) {
              m["selection"]["budget_indices"] = {0, 1};
            }).find("no cells at budget index 1 (cartpole-swingup 400 labels)"),
            std::string::npos);
  EXPECT_NE(with([](json& m) {
              m["suite"]["version"] = "0.2";
            }).find("tiny version 0.2, the baseline of version 0.1"),
            std::string::npos);
  EXPECT_NE(with([](json& m) {
              m["shard"] = {{"index", 0}, {"count", 2}};
            }).find("merge --benchmark"),
            std::string::npos);
  WriteResults((user / "benchmark.json").string(), manifest);
  std::ofstream(dir_ / "other.txt") << "x";
  EXPECT_NE(ErrorOf([&] {
              CompareWithBaseline(user.string(), archive, dir_.string(), "");
            }).find("holds other files"),
            std::string::npos);
}

// The shipped baseline's cheapest cell (muscle, bc, the smallest budget, the
// first seed) rerun with the epochs the archive records: the same labels,
// outcomes and steps on every protocol as archived.
TEST_F(BenchmarkArchiveTest, OneShippedBaselineCellRerunsBitForBit) {
  const json archive = BuiltinBaseline("imitation-v1");
  const BenchmarkSuite suite = ParseSuite(archive["suite"], "the shipped baseline");
  const json* shipped = nullptr;
  for (const json& c : archive["cells"]) {
    if (c["task"] == "muscle" && c["learner"] == "bc" && c["budget_index"] == 0 &&
        c["seed_index"] == 0) {
      shipped = &c;
    }
  }
  ASSERT_NE(shipped, nullptr) << "the shipped baseline has no muscle/bc cell at budget index 0";
  BenchmarkCell cell;
  cell.task = "muscle";
  cell.learner = "bc";
  cell.budget_index = 0;
  cell.budget = suite.Task("muscle").budgets.at(0);
  cell.seed_index = 0;
  cell.seed = (*shipped)["seed"];
  CellRunOptions options;
  options.epochs = (*shipped)["epochs"];
  options.work_dir = (dir_ / "work").string();
  const json rerun =
      ArchiveCell(RunBenchmarkCell(client_.get(), suite, cell, options).run, nullptr);
  EXPECT_EQ(rerun["labels_used"], (*shipped)["labels_used"]);
  EXPECT_EQ(rerun["budget"], (*shipped)["budget"]);
  ASSERT_EQ(rerun["protocols"].size(), (*shipped)["protocols"].size());
  for (const auto& [protocol, outcomes] : (*shipped)["protocols"].items()) {
    EXPECT_EQ(rerun["protocols"][protocol]["outcomes"], outcomes["outcomes"]) << protocol;
    EXPECT_EQ(rerun["protocols"][protocol]["steps"], outcomes["steps"]) << protocol;
  }
}

}  // namespace
}  // namespace demogym
