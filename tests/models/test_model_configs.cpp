// The model configs are described once (ConfigSchema): reading, writing and validation agree.
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <string>

#include "config_schema_checks.hpp"
#include "pickahead/models/manipulation_config.hpp"
#include "pickahead/models/transition_config.hpp"

namespace pickahead {
namespace {

std::string validate_error(const auto& config) {
  try {
    config.validate();
  } catch (const ConfigError& error) {
    return error.what();
  }
  return "";
}

TEST(ManipulationModelConfig, SchemaReadsWhatItWritesAndRefusesOutOfRange) {
  test::expect_consistent_schema(ManipulationModelConfig::schema(), ManipulationModelConfig{}, "model");
  test::expect_consistent_schema(ManipulationModelConfig::schema(), ManipulationModelConfig::tiny(), "model");
  EXPECT_EQ(ManipulationModelConfig::schema().range<int>("conv_channels.conv10").max, 1024);
}

TEST(ManipulationModelConfig, ValidateRefusesWhatReadingWouldRefuse) {
  ManipulationModelConfig config;
  config.conv_channels[2] = 0;
  EXPECT_NE(validate_error(config).find("model.conv_channels.conv3 = 0 is outside [1, 1024]"), std::string::npos)
      << validate_error(config);
  config = {};
  config.dropout = 0.995;  // reading refused it; validating a config set in code did not
  EXPECT_NE(validate_error(config).find("model.dropout"), std::string::npos);
  config = {};
  config.depth_max_m = config.depth_min_m;
  EXPECT_NE(validate_error(config).find("model.depth_max_m"), std::string::npos);
  EXPECT_EQ(validate_error(ManipulationModelConfig{}), "");
}

TEST(ManipulationModelConfig, MetadataRoundTrips) {
  ModelMetadata metadata;
  metadata.config = ManipulationModelConfig::tiny();
  metadata.dataset_id = "data/x.db";
  metadata.created_at = "2024-01-01T00:00:00Z";
  metadata.extra = {{"actions", 5}};
  const nlohmann::json json = nlohmann::json::parse(metadata.to_json().dump());
  const ModelMetadata read = ModelMetadata::from_json(json, "file.pt");
  EXPECT_EQ(read.config, metadata.config);
  EXPECT_EQ(read.dataset_id, metadata.dataset_id);
  EXPECT_EQ(read.extra, metadata.extra);
  EXPECT_EQ(read.to_json(), json);
}

TEST(TransitionModelConfig, SchemaReadsWhatItWritesAndRefusesOutOfRange) {
  for (const auto architecture : {TransitionArchitecture::bicycle, TransitionArchitecture::pix2pix, TransitionArchitecture::vae}) {
    const TransitionModelConfig config = TransitionModelConfig::defaults(architecture);
    test::expect_consistent_schema(TransitionModelConfig::schema(), config, "transition_model");
    EXPECT_EQ(TransitionModelConfig::from_json(nlohmann::json::parse(config.to_json().dump())), config);
    EXPECT_EQ(TransitionModelConfig::from_json(TransitionModelConfig::tiny(architecture).to_json()),
              TransitionModelConfig::tiny(architecture));
  }
  EXPECT_EQ(TransitionModelConfig::schema().info("architecture").choices,
            (std::vector<std::string>{"bicycle", "pix2pix", "vae"}));
}

TEST(TransitionModelConfig, TheDocsNameEveryField) {
  std::ifstream file(std::string(PICKAHEAD_DOCS_DIR) + "/transition.md");
  const std::string docs{std::istreambuf_iterator<char>(file), std::istreambuf_iterator<char>()};
  ASSERT_FALSE(docs.empty());
  for (const FieldInfo& field : TransitionModelConfig::schema().fields()) {
    EXPECT_NE(docs.find(field.name), std::string::npos) << field.name << " is not in docs/transition.md";
  }
}

TEST(TransitionModelConfig, ValidateNamesTheFieldAndItsRange) {
  TransitionModelConfig config;
  config.latent_size = 300;
  EXPECT_NE(validate_error(config).find("transition_model.latent_size = 300 is outside [1, 256]"), std::string::npos)
      << validate_error(config);
  config = {};
  config.depth_min_m = 0.5;
  EXPECT_NE(validate_error(config).find("must be below transition_model.depth_max_m"), std::string::npos);
}

TEST(TransitionModelConfig, MetadataRoundTrips) {
  TransitionMetadata metadata;
  metadata.config = TransitionModelConfig::tiny(TransitionArchitecture::vae);
  metadata.training_command = "pickahead train transition";
  const nlohmann::json json = nlohmann::json::parse(metadata.to_json().dump());
  const TransitionMetadata read = TransitionMetadata::from_json(json, "file.pt");
  EXPECT_EQ(read.config, metadata.config);
  EXPECT_EQ(read.training_command, metadata.training_command);
  EXPECT_EQ(read.to_json(), json);
}

}  // namespace
}  // namespace pickahead
