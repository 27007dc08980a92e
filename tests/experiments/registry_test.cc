// The experiment registry: every built-in experiment is a complete record,
// names are unique and unknown names are NotFound with the list.
#include "experiments/registry.h"

#include <gtest/gtest.h>

#include <set>

#include "core/status.h"

namespace demogym {
namespace {

TEST(ExperimentRegistryTest, EveryExperimentHasANameKindSourceStepsAndPipeline) {
  const ExperimentRegistry& registry = BuiltinExperiments();
  std::set<std::string> names;
  int imitation = 0, identification = 0, dagger = 0;
  for (const Experiment& e : registry.experiments()) {
    EXPECT_FALSE(e.name.empty());
    EXPECT_TRUE(names.insert(e.name).second) << e.name << " twice";
    EXPECT_FALSE(e.source.empty()) << e.name;
    EXPECT_FALSE(e.summary.empty()) << e.name;
    EXPECT_EQ(e.steps.size(), 3u) << e.name;
    EXPECT_TRUE(static_cast<bool>(e.pipeline)) << e.name;
    const std::string kind = ExperimentKindName(e.kind);
    EXPECT_TRUE(kind == "imitation" || kind == "identification" || kind == "dagger") << e.name;
    imitation += e.kind == ExperimentKind::kImitation;
    identification += e.kind == ExperimentKind::kIdentification;
    dagger += e.kind == ExperimentKind::kDagger;
    EXPECT_EQ(&registry.Find(e.name), &e);
  }
  // seed 001's six and the two disturbance sensitivity rows, furuta-bc,
  // muscle-bc, flexarm-bc; the three identification ones
  EXPECT_EQ(imitation, 11);
  EXPECT_EQ(identification, 3);
  // the two DAgger ones and flexarm-dagger
  EXPECT_EQ(dagger, 3);
  for (const char* name : {"cartpole-t1-e1", "cartpole-t2-rand10", "cartpole-t2-rand10-ts0.1",
                           "cartpole-t2-rand10-ts0.02", "furuta-bc", "muscle-bc",
                           "sysid-furuta-nnarmax", "sysid-muscle", "sysid-flexarm",
                           "cartpole-t2-dagger", "furuta-dagger", "flexarm-bc", "flexarm-dagger"}) {
    EXPECT_EQ(names.count(name), 1u) << name;
  }
}

TEST(ExperimentRegistryTest, ListLinesKeepTheirFormat) {
  const ExperimentRegistry& registry = BuiltinExperiments();
  EXPECT_EQ(ListLine(registry.Find("cartpole-t1-e1")),
            "CartPoleSwingUp-v0 bangbang-pd, 5 x 50 s fixed, noise 1 deg / 0.1 (action unit)^2, "
            "source 001: 36/36");
  EXPECT_EQ(ListLine(registry.Find("furuta-bc")),
            "FurutaSwingUp-v0 furuta-energy-lqr, 10 x 15 s random, noise 1 deg / 0.0004 (action "
            "unit)^2, source 000 system, source 001 recipe: -, target >= 30/36");
  const Experiment& flexarm = registry.Find("sysid-flexarm");
  EXPECT_EQ(ListLine(flexarm), "source 002: " + flexarm.summary);
}

TEST(ExperimentRegistryTest, UnknownNamesAreNotFoundWithTheList) {
  const ExperimentRegistry& registry = BuiltinExperiments();
  EXPECT_EQ(registry.FindOrNull("cartpole-t9"), nullptr);
  try {
    registry.Find("cartpole-t9");
    FAIL() << "no NotFound";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kNotFound);
    EXPECT_NE(std::string(e.what()).find("cartpole-t1-e1, "), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("sysid-flexarm"), std::string::npos) << e.what();
  }
}

TEST(ExperimentRegistryTest, IncompleteRecordsAndDuplicatesAreRefused) {
  ExperimentRegistry registry;
  Experiment e = BuiltinExperiments().Find("cartpole-t1-e3");
  registry.Add(e);
  EXPECT_THROW(registry.Add(e), Error);  // twice
  Experiment no_source = e;
  no_source.name = "other";
  no_source.source.clear();
  EXPECT_THROW(registry.Add(no_source), Error);
  Experiment no_pipeline = e;
  no_pipeline.name = "other";
  no_pipeline.pipeline = nullptr;
  EXPECT_THROW(registry.Add(no_pipeline), Error);
  EXPECT_EQ(registry.experiments().size(), 1u);
}

}  // namespace
}  // namespace demogym
