// CollectConfig is described once (ConfigSchema): reading, the dataset's record and the CLI's options.
#include <gtest/gtest.h>

#include <string>

#include "config_schema_checks.hpp"
#include "pickahead/learning/collector.hpp"

namespace pickahead {
namespace {

TEST(CollectConfig, SchemaReadsWhatItWritesAndRefusesOutOfRange) {
  CollectConfig config;
  config.alternate_scenes = {{"blocks", 40}, {"novel", 10}};
  config.also_train_on = {"a.db", "b.db"};
  config.worker = 3;
  test::expect_consistent_schema(CollectConfig::schema(), config, "collect");
  test::expect_consistent_schema(CollectConfig::schema(), CollectConfig{}, "collect");
}

TEST(CollectConfig, ErrorsNameTheAlternateScenesElement) {
  const nlohmann::json json = nlohmann::json::parse(
      R"({"alternate_scenes": [{"object_set": "blocks", "object_count": 40}, {"object_set": "mixed", "object_count": 0}]})");
  try {
    CollectConfig::schema().from_json(json, "collect");
    FAIL() << "an alternate scene without objects was accepted";
  } catch (const ConfigError& error) {
    EXPECT_STREQ(error.what(), "collect.alternate_scenes[1].object_count = 0 is outside [1, 500]");
  }
}

TEST(CollectConfig, RetrainingDefaultsToFewerEpochsThanATrainingFromScratch) {
  EXPECT_EQ(CollectConfig{}.training.max_epochs, 8);
  EXPECT_LT(CollectConfig{}.training.max_epochs, ManipulationTrainingConfig{}.max_epochs);
  EXPECT_EQ(CollectConfig::schema().to_json(CollectConfig{}).at("training").at("max_epochs"), 8);
}

TEST(CollectConfig, TheDatasetsRecordHasTheScheduleAsUsedAndNoLocations) {
  CollectConfig config;
  config.db_path = "data.db";
  config.model_path = "m.pt";
  config.worker = 2;
  config.actions = 3000;
  config.alternate_scenes = {{"blocks", 40}};
  config.policy.objective = GraspObjective::multiple;
  const nlohmann::json robot = {{"sim", "description"}};
  const nlohmann::json record = config.to_json(robot);
  for (const char* left_out : {"db_path", "model_path", "worker", "policy"}) EXPECT_FALSE(record.contains(left_out)) << left_out;
  EXPECT_EQ(record.at("random_actions"), 400);
  EXPECT_EQ(record.at("epsilon_zero_at"), 3000);
  EXPECT_EQ(record.at("objective"), "multiple");
  EXPECT_EQ(record.at("robot"), robot);
  EXPECT_EQ(record.at("alternate_scenes"), config.alternate_scenes_json());
  EXPECT_EQ(record.at("alternate_scenes"), nlohmann::json::parse(R"([{"object_set": "blocks", "object_count": 40}])"));
  EXPECT_EQ(record.at("training"), config.training.to_json());
  EXPECT_EQ(record.at("shift_reward_noise_margin"), config.shift_reward_noise_margin);
  EXPECT_EQ(record.size(), 20u);
}

}  // namespace
}  // namespace pickahead
