// The training configs are described once (ConfigSchema): reading, writing and the ranges the CLI's
// options check agree.
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>

#include "config_schema_checks.hpp"
#include "pickahead/learning/manipulation_training.hpp"
#include "pickahead/learning/transition_training.hpp"

namespace pickahead {
namespace {

TEST(ManipulationTrainingConfig, SchemaReadsWhatItWritesAndRefusesOutOfRange) {
  test::expect_consistent_schema(ManipulationTrainingConfig::schema(), ManipulationTrainingConfig{}, "training");
  ManipulationTrainingConfig config;
  config.seed = std::numeric_limits<std::uint64_t>::max();  // written before, but not read
  config.batch_size = 7;
  config.augment_half_turn = false;
  const auto read = read_config<ManipulationTrainingConfig>(nlohmann::json::parse(config.to_json().dump()), "training");
  EXPECT_EQ(read.seed, config.seed);
  EXPECT_EQ(read.to_json(), config.to_json());
}

TEST(ManipulationTrainingConfig, RangesAreTheCommandLinesRanges) {
  // A batch of one is skipped in training (BatchNorm needs two samples): the CLI's 2 is the bound.
  const auto& schema = ManipulationTrainingConfig::schema();
  EXPECT_EQ(schema.range<int>("batch_size").min, 2);
  EXPECT_EQ(schema.range<int>("batch_size").max, 4096);
  EXPECT_EQ(schema.range<int>("max_epochs").max, 100000);
  EXPECT_EQ(schema.range<double>("learning_rate").min, 1e-7);
  EXPECT_EQ(schema.range<std::uint64_t>("seed").max, std::numeric_limits<std::uint64_t>::max());
  EXPECT_THROW(read_config<ManipulationTrainingConfig>({{"batch_size", 1}}, "training"), ConfigError);
}

TEST(TransitionTrainingConfig, SchemaReadsWhatItWritesAndRefusesOutOfRange) {
  test::expect_consistent_schema(TransitionTrainingConfig::schema(), TransitionTrainingConfig{}, "training");
  TransitionTrainingConfig config;
  config.seed = 3000000000u;  // above the int the seed used to be read through
  config.l1_weight = 0.1 + 0.2;
  const auto read = read_config<TransitionTrainingConfig>(nlohmann::json::parse(config.to_json().dump()), "training");
  EXPECT_EQ(read.seed, config.seed);
  EXPECT_EQ(read.l1_weight, config.l1_weight);
  EXPECT_EQ(read.to_json(), config.to_json());
  EXPECT_EQ(TransitionTrainingConfig::schema().range<int>("batch_size").min, 2);
  EXPECT_EQ(TransitionTrainingConfig::schema().range<int>("epochs").max, 1000000);
}

}  // namespace
}  // namespace pickahead
