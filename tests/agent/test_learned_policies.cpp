// The learned policies' choice (choose_from_maps) on hand-made maps: greedy, neighbourhood scores,
// failed grasps, the shift and empty thresholds, the multiple objective, top_n and epsilon-greedy.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <numbers>
#include <set>
#include <string>
#include <vector>

#include "hand_made_maps.hpp"
#include "pickahead/agent/learned_policy.hpp"
#include "pickahead/robot/gripper.hpp"
#include "config_schema_checks.hpp"

namespace pickahead {
namespace {

using test::HandMade;
using test::same_index;

TEST(LearnedPolicies, GreedyChoosesTheArgmaxAndSkipsWallsAndOutside) {
  HandMade h;
  const MapIndex best = h.central(5, Primitive::grasp_050, 3, -2);
  h.reward(best) = 0.9f;
  h.reward(h.central(2, Primitive::grasp_086, -4, 1)) = 0.85f;
  // Higher, but the fingers would hit a wall / the centre is outside the bin.
  const MapIndex wall = h.at_wall(8, Primitive::grasp_086);
  h.reward(wall) = 0.99f;
  h.reward({0, Primitive::grasp_025, 0, 0}) = 0.98f;  // the map corner is outside the bin
  LearnedPolicyConfig config;
  const auto decision = h.choose(config);
  ASSERT_TRUE(decision.has_value());
  EXPECT_TRUE(same_index(decision->index, best));
  EXPECT_FLOAT_EQ(static_cast<float>(decision->estimated_reward), 0.9f);
  EXPECT_FALSE(decision->explored);
  const Pose pose = h.maps.geometry.pose(h.image, best.rotation, best.v, best.u);
  EXPECT_DOUBLE_EQ(decision->action.pose.x, pose.x);
  EXPECT_DOUBLE_EQ(decision->action.pose.y, pose.y);
  EXPECT_DOUBLE_EQ(decision->action.pose.a, pose.a);
  EXPECT_DOUBLE_EQ(decision->action.pose.z, action_height(h.image, pose.x, pose.y, pose.a, best.primitive));
  EXPECT_EQ(decision->action.primitive, Primitive::grasp_050);
  EXPECT_FALSE(fingers_hit_wall(decision->action, h.bin));
}

// A lone peak loses against a broad plateau once grasps score their neighbourhood; the decision still
// reports the chosen cell's own reward, and the shift threshold compares that reward.
TEST(LearnedPolicies, NeighbourhoodScoresPreferBroadOptima) {
  HandMade h;
  const MapIndex peak = h.central(3, Primitive::grasp_070, -5, 4);
  h.reward(peak) = 0.97f;
  const MapIndex plateau = h.central(9, Primitive::grasp_050, 4, -3);
  for (int dv = -1; dv <= 1; ++dv) {
    for (int du = -1; du <= 1; ++du) h.reward(h.central(9, Primitive::grasp_050, 4 + dv, -3 + du)) = 0.8f;
  }
  h.reward(plateau) = 0.9f;
  LearnedPolicyConfig config;
  EXPECT_TRUE(same_index(h.choose(config)->index, peak));
  config.grasp_neighbourhood_cells = 1;
  for (const NeighbourhoodStatistic value : {NeighbourhoodStatistic::mean, NeighbourhoodStatistic::min}) {
    config.grasp_neighbourhood_statistic = value;
    const std::string statistic = to_string(value);
    const auto decision = h.choose(config);
    ASSERT_TRUE(decision.has_value());
    EXPECT_TRUE(same_index(decision->index, plateau)) << statistic;
    EXPECT_FLOAT_EQ(static_cast<float>(decision->estimated_reward), 0.9f) << statistic;
    EXPECT_TRUE(is_grasp(decision->action.primitive)) << statistic << ": the 0.9 reward is above the shift threshold";
  }
  nlohmann::json bad = {{"grasp_neighbourhood_statistic", "median"}};
  ConfigReader reader(bad, "policy");
  try {
    config.read(reader);
    ADD_FAILURE() << "an unknown statistic was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("grasp_neighbourhood_statistic"), std::string::npos) << e.what();
  }
}

// The collection's exploration over primitives: only the given opening's grasps (no shifts), or only one
// shift direction (no grasps); the height rule and the primitive come from JSON, with errors that name
// the field.
TEST(LearnedPolicies, OnlyOnePrimitiveAndTheHeightRuleFromJson) {
  HandMade h;
  const MapIndex best = h.central(5, Primitive::grasp_070, 3, -2);
  const MapIndex narrow = h.central(2, Primitive::grasp_025, -1, 1);
  h.reward(best) = 0.95f;
  h.reward(narrow) = 0.4f;
  LearnedPolicyConfig config;
  EXPECT_TRUE(same_index(h.choose(config)->index, best));
  nlohmann::json text = {{"only_primitive", 0}, {"shift_below_grasp_reward", 0.0},
                         {"height", {{"grasp_above_jaw_m", 0.008}}}};
  ConfigReader reader(text, "policy");
  config.read(reader);
  EXPECT_EQ(config.only_primitive, 0);
  EXPECT_EQ(config.height.grasp_above_jaw_m, 0.008);
  const auto decision = h.choose(config);
  ASSERT_TRUE(decision.has_value());
  EXPECT_TRUE(same_index(decision->index, narrow));
  // A shift direction: its best shift, below the empty threshold and below the other direction's, and
  // no grasp (the thresholds at 0, as the collection's exploration sets them; psi is 0.1 elsewhere).
  const MapIndex shift = h.central(3, Primitive::shift_y, 2, 2);
  const MapIndex other_shift = h.central(3, Primitive::shift_x, 2, 2);
  h.reward(shift) = 0.2f;
  h.reward(other_shift) = 0.5f;
  config.only_primitive = index_of(Primitive::shift_y);
  config.empty_below_reward = 0.0;
  const auto shifted = h.choose(config);
  ASSERT_TRUE(shifted.has_value());
  EXPECT_TRUE(same_index(shifted->index, shift));
  for (const nlohmann::json& bad : {nlohmann::json{{"only_primitive", 6}},
                                    nlohmann::json{{"height", {{"grasp_above_jaw_m", 0.2}}}}}) {
    ConfigReader bad_reader(bad, "policy");
    LearnedPolicyConfig c;
    try {
      c.read(bad_reader);
      ADD_FAILURE() << "accepted " << bad.dump();
    } catch (const ConfigError& e) {
      const std::string field = bad.contains("height") ? "height.grasp_above_jaw_m" : "only_primitive";
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  }
}

// A failed grasp is not chosen again: neither its cell nor a neighbour within the radius at a yaw within
// the angle (modulo a half turn). Other primitives at the same place, other bins, and cells just outside
// the radius stay valid.
TEST(LearnedPolicies, FailedGraspsAreNotRepeated) {
  HandMade h;
  const MapIndex best = h.central(5, Primitive::grasp_050, 3, -2);
  const MapIndex neighbour = h.central(5, Primitive::grasp_050, 3, -1);  // 6.25 mm away
  const MapIndex far = h.central(5, Primitive::grasp_050, 3, 0);         // 12.5 mm away
  const MapIndex other_primitive = h.central(5, Primitive::grasp_070, 3, -2);
  h.reward(best) = 0.95f;
  h.reward(neighbour) = 0.94f;
  h.reward(other_primitive) = 0.93f;
  h.reward(far) = 0.92f;
  LearnedPolicyConfig config;
  const auto first = h.choose(config);
  ASSERT_TRUE(first.has_value());
  ASSERT_TRUE(same_index(first->index, best));

  std::vector<Action> failed = {first->action};
  const auto second = h.choose(config, 1, failed);
  ASSERT_TRUE(second.has_value());
  EXPECT_TRUE(same_index(second->index, other_primitive)) << "rotation " << second->index.rotation << " v "
                                                          << second->index.v << " u " << second->index.u;
  // The same failure turned by a half turn is the same grasp; in another bin it is another grasp.
  failed.front().pose.a += std::numbers::pi;
  EXPECT_TRUE(same_index(h.choose(config, 1, failed)->index, other_primitive));
  failed.front().bin = 1;
  EXPECT_TRUE(same_index(h.choose(config, 1, failed)->index, best));

  failed = {first->action, second->action};
  EXPECT_TRUE(same_index(h.choose(config, 1, failed)->index, far));
  config.failed_grasp_radius_m = 0.0;  // off
  EXPECT_TRUE(same_index(h.choose(config, 1, failed)->index, best));

  config = {};
  Action turned = first->action;
  turned.pose.a += config.failed_grasp_angle_rad + 0.05;
  EXPECT_FALSE(repeats_failed_grasp(first->action, {turned}, config));
  turned.pose.a = first->action.pose.a + config.failed_grasp_angle_rad - 0.05;
  EXPECT_TRUE(repeats_failed_grasp(first->action, {turned}, config));
}

TEST(LearnedPolicies, ShiftBelowThresholdAndEmptyBin) {
  HandMade h;
  const MapIndex grasp = h.central(1, Primitive::grasp_070);
  h.reward(grasp) = 0.5f;  // below 0.6: look for a shift
  const MapIndex shift = h.central(9, Primitive::shift_y, 2, 2);
  h.reward(shift) = 0.7f;
  LearnedPolicyConfig config;
  auto decision = h.choose(config);
  ASSERT_TRUE(decision.has_value());
  EXPECT_TRUE(same_index(decision->index, shift));
  EXPECT_NEAR(decision->best_grasp_reward, 0.5, 1e-6);

  // A weak shift: grasp the 0.5 anyway (above the 0.3 empty threshold).
  h.reward(shift) = 0.2f;
  decision = h.choose(config);
  ASSERT_TRUE(decision.has_value());
  EXPECT_TRUE(same_index(decision->index, grasp));

  // Without shifts likewise; below 0.3 everywhere: empty.
  config.shifts = false;
  h.reward(shift) = 0.7f;
  decision = h.choose(config);
  ASSERT_TRUE(decision.has_value());
  EXPECT_TRUE(same_index(decision->index, grasp));
  h.reward(grasp) = 0.25f;
  EXPECT_FALSE(h.choose(config).has_value());
  config.shifts = true;
  h.reward(shift) = 0.29f;
  EXPECT_FALSE(h.choose(config).has_value());
}

TEST(LearnedPolicies, MultipleMaximisesExpectedObjects) {
  HandMade h;
  const MapIndex sure_single = h.central(4, Primitive::grasp_050, 1, 1);
  h.reward(sure_single) = 0.95f;
  h.set_types(4, sure_single.v, sure_single.u, 0.05f, 0.95f, 0.0f);  // E = 0.95 (1 + 0)
  const MapIndex double_grasp = h.central(7, Primitive::grasp_086, -3, 2);
  h.reward(double_grasp) = 0.7f;
  h.set_types(7, double_grasp.v, double_grasp.u, 0.1f, 0.2f, 0.7f);  // E = 0.7 (1 + 0.7 / 0.9)
  const MapIndex unlikely = h.central(10, Primitive::grasp_070, 4, -4);
  h.reward(unlikely) = 0.5f;  // not predicted to succeed: ignored despite E = 1
  h.set_types(10, unlikely.v, unlikely.u, 0.0f, 0.0f, 1.0f);

  LearnedPolicyConfig config;
  auto decision = h.choose(config);
  ASSERT_TRUE(decision.has_value());
  EXPECT_TRUE(same_index(decision->index, sure_single));  // single: the highest reward

  config.objective = GraspObjective::multiple;
  decision = h.choose(config);
  ASSERT_TRUE(decision.has_value());
  EXPECT_TRUE(same_index(decision->index, double_grasp));
  const double expected = 0.7 * (1.0 + 0.7 / 0.9);
  EXPECT_NEAR(decision->score, expected, 1e-6);
  EXPECT_NEAR(decision->estimated_reward, 0.7, 1e-6);
  EXPECT_NEAR(expected_objects(0.7, h.maps, 7, double_grasp.v, double_grasp.u), expected, 1e-6);
  // The success probability is the primitive's reward, not the type head's (which has no primitive
  // input): a surer grasp with an even share of several objects wins.
  const MapIndex sure_share = h.central(1, Primitive::grasp_086, 2, -3);
  h.reward(sure_share) = 0.95f;
  h.set_types(1, sure_share.v, sure_share.u, 0.5f, 0.25f, 0.25f);  // E = 0.95 (1 + 0.5) = 1.425
  decision = h.choose(config);
  ASSERT_TRUE(decision.has_value());
  EXPECT_TRUE(same_index(decision->index, sure_share));
  EXPECT_NEAR(decision->score, 1.425, 1e-5);
}

TEST(LearnedPolicies, TopNAndEpsilonGreedy) {
  HandMade h;
  std::vector<MapIndex> top = {h.central(0, Primitive::grasp_025, 1, 0), h.central(6, Primitive::grasp_050, -2, 3),
                               h.central(12, Primitive::grasp_070, 0, -5)};
  float value = 0.9f;
  for (const auto& i : top) h.reward(i) = (value -= 0.01f);
  h.reward(h.central(3, Primitive::grasp_025, 5, 5)) = 0.8f;  // fourth
  LearnedPolicyConfig config;
  config.selection = ActionSelection::top_n;
  config.top_n = 3;
  std::map<int, int> seen;
  for (std::uint64_t seed = 0; seed < 60; ++seed) {
    const auto decision = h.choose(config, seed);
    ASSERT_TRUE(decision.has_value());
    const auto it = std::find_if(top.begin(), top.end(), [&](const MapIndex& i) { return same_index(i, decision->index); });
    ASSERT_NE(it, top.end()) << "chose a cell outside the top 3";
    ++seen[static_cast<int>(it - top.begin())];
  }
  EXPECT_EQ(seen.size(), 3u);

  // epsilon = 1: always a random valid action; epsilon = 0: greedy.
  config.selection = ActionSelection::epsilon_greedy;
  config.epsilon = 1.0;
  std::set<int> primitives;
  for (std::uint64_t seed = 0; seed < 40; ++seed) {
    const auto decision = h.choose(config, seed);
    ASSERT_TRUE(decision.has_value());
    EXPECT_TRUE(decision->explored);
    EXPECT_TRUE(h.bin.contains_xy(decision->action.pose.x, decision->action.pose.y));
    EXPECT_FALSE(fingers_hit_wall(decision->action, h.bin));
    primitives.insert(index_of(decision->action.primitive));
  }
  EXPECT_GE(primitives.size(), 4u);
  config.epsilon = 0.0;
  const auto greedy = h.choose(config);
  ASSERT_TRUE(greedy.has_value());
  EXPECT_TRUE(same_index(greedy->index, top[0]));
  EXPECT_FALSE(greedy->explored);
}


}  // namespace
}  // namespace pickahead

namespace pickahead {
namespace {

// The planner's candidates: best first, near-duplicates of the same kind suppressed (a neighbouring cell,
// another opening at the same place), another kind at the same place kept, nothing below the empty
// threshold.
TEST(RankedActions, DistinctBestFirstAndNothingBelowTheEmptyThreshold) {
  test::HandMade h;
  const MapIndex best = h.central(5, Primitive::grasp_050, 3, -2);
  h.reward(best) = 0.9f;
  h.reward(h.central(5, Primitive::grasp_050, 3, -1)) = 0.89f;  // the next cell: 6 mm away
  h.reward(h.central(5, Primitive::grasp_086, 3, -2)) = 0.88f;  // a wider grasp at the same place
  const MapIndex far = h.central(5, Primitive::grasp_025, -8, 4);
  h.reward(far) = 0.8f;
  const MapIndex shift = h.central(5, Primitive::shift_x, 3, -2);
  h.reward(shift) = 0.7f;
  LearnedPolicyConfig config;
  const std::vector<RankedAction> ranked = ranked_actions(h.maps, h.image, h.bin, 0, config, 5);
  ASSERT_EQ(ranked.size(), 3u);
  EXPECT_TRUE(test::same_index(ranked[0].index, best));
  EXPECT_TRUE(test::same_index(ranked[1].index, far));
  EXPECT_TRUE(test::same_index(ranked[2].index, shift));
  for (const RankedAction& r : ranked) {
    EXPECT_DOUBLE_EQ(r.lower_bound, r.reward);  // no uncertainty on a measured image
    EXPECT_EQ(r.sigma, 0.0);
    EXPECT_FALSE(fingers_hit_wall(r.action, h.bin));
  }
  // count bounds the result; without shifts only grasps.
  EXPECT_EQ(ranked_actions(h.maps, h.image, h.bin, 0, config, 1).size(), 1u);
  config.shifts = false;
  const std::vector<RankedAction> grasps = ranked_actions(h.maps, h.image, h.bin, 0, config, 5);
  ASSERT_EQ(grasps.size(), 2u);
  EXPECT_TRUE(is_grasp(grasps[1].action.primitive));
  // With an uncertainty the order is by lower bound: a large sigma_a sends the best reward last.
  config.shifts = true;
  ActionUncertainty uncertainty{1.0, 16, [&](const std::vector<MapIndex>& cells) {
                                  std::vector<float> v;
                                  for (const MapIndex& c : cells) v.push_back(test::same_index(c, best) ? 0.36f : 0.0f);
                                  return v;
                                }};
  const std::vector<RankedAction> bounded = ranked_actions(h.maps, h.image, h.bin, 0, config, 5, {}, {}, &uncertainty);
  ASSERT_EQ(bounded.size(), 3u);
  EXPECT_TRUE(test::same_index(bounded[2].index, best));
  EXPECT_NEAR(bounded[2].sigma, 0.6, 1e-6);
  EXPECT_NEAR(bounded[2].lower_bound, 0.3, 1e-6);
}

}  // namespace
TEST(LearnedPolicyConfig, SchemaReadsBackAndChecksEveryBound) {
  pickahead::test::expect_consistent_schema(LearnedPolicyConfig::schema(), LearnedPolicyConfig{}, "policy");
  // alpha has one range (it was 0-100 in one place and 0-1000 in another).
  EXPECT_EQ(LearnedPolicyConfig::schema().range<double>("lcb_alpha").max, 100.0);
}

}  // namespace pickahead
