// The experiments' registry: one entry per experiment, each complete, the reproduce stages a pipeline.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "pickahead/experiments/registry.hpp"

namespace pickahead {
namespace {

TEST(ExperimentRegistry, EveryEntryIsCompleteAndNamedOnce) {
  std::set<std::string> names;
  for (const ExperimentEntry& entry : experiment_registry()) {
    EXPECT_TRUE(names.insert(entry.name).second) << entry.name << " is registered twice";
    EXPECT_FALSE(entry.title.empty()) << entry.name;
    EXPECT_FALSE(entry.what.empty()) << entry.name;
    EXPECT_FALSE(entry.paper.empty()) << entry.name;
    EXPECT_FALSE(entry.command.empty()) << entry.name;
    EXPECT_FALSE(entry.result_fields.empty()) << entry.name;
    EXPECT_EQ(find_experiment(entry.name), &entry);
    EXPECT_EQ(entry.to_json().at("name"), entry.name);
  }
  EXPECT_EQ(find_experiment("no-such-experiment"), nullptr);
  for (const char* paper : {"box-and-blocks", "grasp-rate-vs-step", "transition", "planning", "generalisation"}) {
    EXPECT_NE(find_experiment(paper), nullptr) << paper;
  }
}

TEST(ExperimentRegistry, AnExperimentThatIsOneUnitHasAnOptionForEachOfItsSettings) {
  int units = 0;
  for (const ExperimentEntry& entry : experiment_registry()) {
    if (!entry.run) {
      EXPECT_TRUE(entry.settings.options.empty()) << entry.name;
      continue;
    }
    ++units;
    EXPECT_EQ(entry.settings.options.size(), entry.settings.fields.size()) << entry.name;
    for (const auto& option : entry.settings.options) {
      EXPECT_NO_THROW(find_field(entry.settings.fields, option.field)) << entry.name << ": " << option.field;
      EXPECT_EQ(option.option.rfind("--", 0), 0u) << option.option;
      EXPECT_TRUE(entry.settings.defaults.contains(option.field)) << entry.name << ": " << option.field;
    }
  }
  EXPECT_GE(units, 3);  // predictions, generalisation, timing
}

TEST(ExperimentRegistry, ReproduceStagesAreOrderedOnceEachWithFig7BeforeTheRowsThatPredict) {
  const auto stages = reproduce_stages();
  ASSERT_GE(stages.size(), 8u);
  std::set<int> steps;
  for (std::size_t k = 0; k < stages.size(); ++k) {
    EXPECT_TRUE(steps.insert(stages[k]->reproduce_step).second) << stages[k]->name;
    if (k > 0) {
      EXPECT_LT(stages[k - 1]->reproduce_step, stages[k]->reproduce_step);
    }
    EXPECT_EQ(stages[k]->reproduce_stage(), "exp-" + stages[k]->name);
    EXPECT_FALSE(stages[k]->reproduce_arguments.empty()) << stages[k]->name;
  }
  // Fig. 7 writes the run's prediction config, which Box and Blocks and planning read.
  EXPECT_LT(find_experiment("grasp-rate-vs-step")->reproduce_step, find_experiment("box-and-blocks")->reproduce_step);
  EXPECT_LT(find_experiment("grasp-rate-vs-step")->reproduce_step, find_experiment("planning")->reproduce_step);
}

}  // namespace
}  // namespace pickahead
