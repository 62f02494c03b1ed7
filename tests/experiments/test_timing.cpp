// Experiment "timing" as one unit: its settings' schema, its registration and its run on the scripted
// robot with tiny untrained M and T.
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "config_schema_checks.hpp"
#include "pickahead/experiments/timing.hpp"
#include "scripted_inputs.hpp"

namespace pickahead {
namespace {

TEST(Timing, SettingsSchemaReadsWhatItWritesAndRefusesOutOfRange) {
  test::expect_consistent_schema(TimingSettings::schema(), TimingSettings{}, "timing");
  EXPECT_EQ(TimingSettings::schema().range<int>("plan_depth").max, 8);
}

TEST(Timing, IsRegisteredWithItsDefaults) {
  const ExperimentEntry* entry = find_experiment("timing");
  ASSERT_NE(entry, nullptr);
  EXPECT_EQ(entry->settings.defaults.at("repeats"), 5);
  EXPECT_EQ(entry->settings.defaults.at("plan_depth"), 4);
}

TEST(Timing, RunTimesEveryPartOnTheScriptedRobot) {
  const auto manipulation = ManipulationModelHandle::create(ManipulationModelConfig::tiny(), 1);
  const auto transition = TransitionModelHandle::create(TransitionModelConfig::tiny(TransitionArchitecture::bicycle), 2);
  ExperimentInputs inputs = test::scripted_inputs(manipulation, "m.pt", transition, 3);
  inputs.objects = "blocks";
  std::vector<std::string> lines;
  inputs.progress_sink = [&](std::string_view line) { lines.emplace_back(line); };
  const nlohmann::json result =
      find_experiment("timing")->run(nlohmann::json::parse(R"({"repeats": 1, "plan_depth": 1})"), inputs);
  ASSERT_EQ(result.at("rows").size(), 9u);
  for (const auto& row : result.at("rows")) {
    EXPECT_EQ(row.at("repeats"), 1) << row.at("name");
    EXPECT_LE(row.at("min_ms").get<double>(), row.at("max_ms").get<double>());
  }
  EXPECT_EQ(result.at("model"), "m.pt");
  EXPECT_EQ(result.at("seed"), 3);
  EXPECT_EQ(lines.size(), 10u);  // the header and one line a part
  EXPECT_THROW(find_experiment("timing")->run(nlohmann::json::parse(R"({"repeats": 0})"), inputs), ConfigError);
}

}  // namespace
}  // namespace pickahead
