// Experiments "predictions" (predict --out-dir) and "generalisation" as units, and the prediction
// sequences they share: on the scripted robot with tiny untrained M and T.
#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <unistd.h>

#include "config_schema_checks.hpp"
#include "pickahead/experiments/generalisation.hpp"
#include "scripted_inputs.hpp"

namespace pickahead {
namespace {

struct TinyModels {
  std::filesystem::path folder = std::filesystem::temp_directory_path() / ("pickahead_generalisation_" + std::to_string(::getpid()));
  ManipulationModelHandle manipulation = ManipulationModelHandle::create(ManipulationModelConfig::tiny(), 1);
  TransitionModelHandle transition = TransitionModelHandle::create(TransitionModelConfig::tiny(TransitionArchitecture::bicycle), 2);
  std::vector<std::string> parts;

  TinyModels() {
    std::filesystem::remove_all(folder);
    std::filesystem::create_directories(folder);
    manipulation.save((folder / "m.pt").string(), {});
  }
  ~TinyModels() { std::filesystem::remove_all(folder); }

  ExperimentInputs inputs() {
    ExperimentInputs in = test::scripted_inputs(manipulation, (folder / "m.pt").string(), transition, 7);
    in.objects = "novel";
    in.policy.model_path = in.manipulation_path;
    // The untrained M's rewards are arbitrary: act on them, in a small region so that it stays quick.
    in.policy.policy_overrides = {{"empty_below_reward", 0.0}, {"maps", {{"rotations", 2}, {"region_side_m", 0.06}}}};
    in.out = folder / "out";
    in.on_part = [this](const std::string& part, const nlohmann::json&) { parts.push_back(part); };
    return in;
  }
};

TEST(Generalisation, SettingsSchemaReadsWhatItWritesWithTheExperimentsDefaults) {
  test::expect_consistent_schema(GeneralisationSettings::schema(), GeneralisationSettings{}, "generalisation");
  EXPECT_EQ(GeneralisationSettings{}.episodes, GraspRateConfig{}.episodes);
  EXPECT_EQ(GeneralisationSettings{}.steps, PredictionSequenceConfig{}.steps);
  ASSERT_NE(find_experiment("generalisation"), nullptr);
  EXPECT_EQ(find_experiment("generalisation")->settings.defaults.at("sequences"), 3);
}

TEST(Generalisation, SequencesArePicturedAndAveragedByStep) {
  TinyModels models;
  const nlohmann::json result = run_prediction_sequences(2, 2, models.inputs());
  ASSERT_EQ(result.at("sequences").size(), 2u);
  EXPECT_EQ(result.at("sequences")[0].at("seed"), 7);
  EXPECT_EQ(result.at("sequences")[1].at("seed"), 8);
  EXPECT_EQ(models.parts, (std::vector<std::string>{"sequence", "sequence"}));
  ASSERT_FALSE(result.at("by_step").empty());
  EXPECT_EQ(result.at("by_step")[0].at("sequences"), 2);
  for (const auto& [file, caption] : result.at("pictures").items()) {
    EXPECT_TRUE(std::filesystem::is_regular_file(models.folder / "out" / file)) << file;
  }
}

TEST(Predictions, RunIsTheSequencesWithTheScene) {
  TinyModels models;
  const nlohmann::json result =
      find_experiment("predictions")->run(nlohmann::json::parse(R"({"sequences": 1, "steps": 1})"), models.inputs());
  for (const char* field : {"sequences", "by_step", "pictures", "seed"}) EXPECT_TRUE(result.contains(field)) << field;
  EXPECT_EQ(result.at("sequences").size(), 1u);
  EXPECT_EQ(result.at("objects"), "novel");
  EXPECT_EQ(result.at("count"), 12);
  EXPECT_EQ(result.at("seed"), 7);
  EXPECT_THROW(find_experiment("predictions")->run(nlohmann::json::parse(R"({"steps": 0})"), models.inputs()), ConfigError);
}

TEST(Generalisation, RunMeasuresTheGraspRateThenTheSequences) {
  TinyModels models;
  const nlohmann::json result = find_experiment("generalisation")
                                    ->run(nlohmann::json::parse(R"({"episodes": 1, "grasps": 2, "sequences": 1, "steps": 1})"),
                                          models.inputs());
  for (const char* field : {"grasp_rate", "attempts", "successes", "sequences", "by_step", "seed"}) {
    EXPECT_TRUE(result.contains(field)) << field;
  }
  EXPECT_EQ(result.at("grasps"), 2);
  EXPECT_EQ(result.at("objects"), "novel");
  EXPECT_EQ(result.at("sequences").size(), 1u);
  ASSERT_FALSE(models.parts.empty());
  EXPECT_EQ(models.parts.front(), "grasp_rate");
}

}  // namespace
}  // namespace pickahead
