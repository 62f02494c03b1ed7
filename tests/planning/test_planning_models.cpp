// The learned side of planning with tiny networks: M's candidates on a state and on a child predicted by T
// (the child's incremental maps give the candidates a fresh computation gives), and a whole plan.
#include <gtest/gtest.h>

#include <random>

#include "hand_made_maps.hpp"
#include "pickahead/planning/planning_models.hpp"

namespace pickahead {
namespace {

using test::bin_image;
using test::test_bin;
using test::test_blocks;

LearnedPolicyConfig tiny_policy_config() {
  LearnedPolicyConfig config;
  config.maps.rotations = 2;
  config.empty_below_reward = 0.0;  // an untrained M: every candidate counts
  return config;
}

TEST(LearnedProposer, ChildrenReuseTheParentsMapsAndGetTheSameCandidates) {
  const BinGeometry bin = test_bin();
  const Observation root = Observation::measured(bin_image(bin, test_blocks(bin)), 0, bin);
  const auto manipulation = ManipulationModelHandle::create(ManipulationModelConfig::tiny(), 3);
  const auto transition = TransitionModelHandle::create(TransitionModelConfig::tiny(TransitionArchitecture::bicycle), 4);
  LearnedProposer proposer(manipulation, tiny_policy_config());
  const auto root_proposal = proposer.propose({{&root, nullptr}}, 5);
  ASSERT_EQ(root_proposal.size(), 1u);
  const std::vector<PlanCandidate>& candidates = root_proposal.front().candidates;
  ASSERT_EQ(candidates.size(), 5u);
  for (std::size_t k = 1; k < candidates.size(); ++k) {
    EXPECT_GE(candidates[k - 1].lower_bound, candidates[k].lower_bound);
  }
  for (const PlanCandidate& c : candidates) EXPECT_EQ(c.choice.estimated_sigma.value_or(-1.0), 0.0);

  // Two children through T in one batch, predicted with the planner's patch.
  TransitionPredictor predictor(transition, 4, 1, planning_patch_config());
  TransitionPlanningModel model(predictor);
  std::vector<PlanningModel::Request> requests;
  for (int k = 0; k < 2; ++k) requests.push_back({&root, nullptr, candidates[static_cast<std::size_t>(k)].choice, 1.0});
  const auto children = model.expand(requests);
  ASSERT_EQ(children.size(), 2u);
  for (const auto& child : children) {
    EXPECT_TRUE(child.state.is_predicted());
    EXPECT_EQ(child.state.steps_since_image, 1);
    // From the parent's maps, and from scratch: the same candidates (maps equal up to float rounding).
    const auto reused = proposer.propose({{&child.state, root_proposal.front().memo.get()}}, 5).front().candidates;
    const auto fresh = proposer.propose({{&child.state, nullptr}}, 5).front().candidates;
    ASSERT_EQ(reused.size(), fresh.size());
    for (std::size_t k = 0; k < reused.size(); ++k) {
      EXPECT_NEAR(reused[k].lower_bound, fresh[k].lower_bound, 1e-5);
      EXPECT_NEAR(reused[k].choice.action.pose.x, fresh[k].choice.action.pose.x, 1e-9);
      EXPECT_EQ(reused[k].choice.action.primitive, fresh[k].choice.action.primitive);
    }
  }
}

TEST(LearnedProposer, AWholePlanWithTinyNetworks) {
  const BinGeometry bin = test_bin();
  const Observation root = Observation::measured(bin_image(bin, test_blocks(bin)), 0, bin);
  LearnedProposer proposer(ManipulationModelHandle::create(ManipulationModelConfig::tiny(), 3), tiny_policy_config());
  TransitionPredictor predictor(TransitionModelHandle::create(TransitionModelConfig::tiny(TransitionArchitecture::bicycle), 4),
                                4, 1, planning_patch_config());
  TransitionPlanningModel model(predictor);
  PlannerConfig config;
  config.depth = 2;
  config.branching = 2;
  config.empty_below_lower_bound = 0.0;
  Planner planner(proposer, model, config);
  std::mt19937_64 rng(2);
  const Plan plan = planner.plan(root, rng);
  EXPECT_EQ(plan.nodes.size(), 7u);  // 1 + 2 + 4
  EXPECT_EQ(plan.levels, 2);
  EXPECT_EQ(plan.best_path.size(), 3u);
  ASSERT_TRUE(plan.first_choice());
  for (const PlanNode& node : plan.nodes) {
    EXPECT_EQ(node.state.is_predicted(), node.depth > 0);
    EXPECT_EQ(node.state.steps_since_image, node.depth);
  }
  PlanningPolicy policy("planned", planner);
  EXPECT_TRUE(policy.decide(root, rng).has_value());
  EXPECT_EQ(policy.plans(), 1);
  EXPECT_GT(policy.plan_time_s(), 0.0);
}

}  // namespace
}  // namespace pickahead
