// experiment physics at a tiny size: every figure is there and the ones with bounds judge them right.

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>

#include "pickahead/experiments/physics_check.hpp"

namespace pickahead {
namespace {

TEST(PhysicsFigures, BoundsJudgeTheValue) {
  EXPECT_TRUE(figure_at_most("x", 1.0, "mm", 1.0).within);
  EXPECT_FALSE(figure_at_most("x", 1.01, "mm", 1.0).within);
  EXPECT_TRUE(figure_at_least("x", 2.5, "cm", 2.5).within);
  EXPECT_FALSE(figure_at_least("x", 2.4, "cm", 2.5).within);
  EXPECT_EQ(figure_at_most("x", 0.5, "mm", 1.0).bound, "<= 1");
  EXPECT_EQ(figure_at_least("x", 0.5, "cm", 2.5).bound, ">= 2.5");
  EXPECT_TRUE(figure("x", 1e9, "").within);
  PhysicsCheck check;
  check.figures = {figure_at_most("a", 0.5, "", 1.0), figure_at_least("b", 3.0, "", 2.5)};
  EXPECT_TRUE(check.all_within());
  check.figures.push_back(figure_at_most("c", 2.0, "", 1.0));
  EXPECT_FALSE(check.all_within());
  EXPECT_FALSE(check.to_json().at("all_within").get<bool>());
  EXPECT_EQ(check.to_json().at("rows").size(), 3u);
}

TEST(PhysicsCheck, TinyRunMeasuresEveryPartWithinTheBounds) {
  PhysicsCheckConfig config;
  config.seed = 3;
  config.episodes = 1;
  config.actions = 3;
  config.edge_trials = 2;
  config.shift_trials = 2;
  long long last_done = 0, last_total = 0;
  const PhysicsCheck check = run_physics_check(config, [&](long long done, long long total, const std::string&) {
    EXPECT_EQ(done, last_done + 1);
    last_done = done;
    last_total = total;
  });
  EXPECT_EQ(last_done, last_total);
  EXPECT_GT(check.actions, 0);
  std::set<std::string> names;
  // The parts of set-up scenes meet their bounds at any size (a wrong motion breaks them); the pile
  // figures need hundreds of actions (docs/simulation.md, "Fidelity").
  const std::set<std::string> set_up = {"edge grasps 2 mm below the top that lift the cube",
                                        "edge grasps 10 mm below the top that lift the cube",
                                        "cube dragged by a shift on its top, least",
                                        "cube pushed by a shift against its side, least", "lowest finger tip of a shift",
                                        "release speed of held objects, max"};
  for (const PhysicsFigure& f : check.figures) {
    EXPECT_TRUE(std::isfinite(f.value)) << f.name;
    EXPECT_TRUE(names.insert(f.name).second) << "twice: " << f.name;
    if (set_up.count(f.name)) {
      EXPECT_TRUE(f.within) << f.name << " = " << f.value << " " << f.unit << ", bound " << f.bound;
    }
  }
  for (const char* expected : {"penetration during an action, max", "penetration at rest, max",
                               "force overshoot over the threshold, max", "edge grasps 2 mm below the top that lift the cube",
                               "cube dragged by a shift on its top, least", "cube pushed by a shift against its side, least"}) {
    EXPECT_TRUE(names.count(expected)) << expected;
  }
  const nlohmann::json j = check.to_json();
  EXPECT_TRUE(j.at("details").contains("piles"));
  EXPECT_EQ(j.at("details").at("edge_trials").get<int>(), 2);
}

TEST(PhysicsCheck, ConfigSchemaNamesBadFields) {
  EXPECT_THROW(PhysicsCheckConfig::schema().from_json(nlohmann::json{{"episodes", -1}}, ""), ConfigError);
  EXPECT_THROW(PhysicsCheckConfig::schema().from_json(nlohmann::json{{"shift_share", 1.5}}, ""), ConfigError);
  const PhysicsCheckConfig c = PhysicsCheckConfig::schema().from_json(nlohmann::json{{"actions", 7}}, "");
  EXPECT_EQ(c.actions, 7);
  EXPECT_EQ(c.episodes, PhysicsCheckConfig{}.episodes);
}

}  // namespace
}  // namespace pickahead
