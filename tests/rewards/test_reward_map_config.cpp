// RewardMapConfig is described once (ConfigSchema): reading, writing and the checks of configs set in
// code agree.
#include <gtest/gtest.h>

#include <string>

#include "config_schema_checks.hpp"
#include "pickahead/rewards/reward_maps.hpp"

namespace pickahead {
namespace {

TEST(RewardMaps, ConfigSchemaReadsWhatItWritesAndRefusesOutOfRange) {
  test::expect_consistent_schema(RewardMapConfig::schema(), RewardMapConfig{}, "maps");
  RewardMapConfig config;
  config.rotations = 0;  // set in code: refused like a file's, naming the field
  try {
    reward_map_angles(config);
    ADD_FAILURE() << "0 rotations accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("maps.rotations = 0 is outside [1, 360]"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace pickahead
