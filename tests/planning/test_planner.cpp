// The planner on a tiny hand-made problem whose best path is known: the paper's three cubes in a row at a
// wall, abstracted. Cubes L, M, R; a cube can be grasped when it was shifted or has no unshifted neighbour
// left in the row. Greedy shifts L first (its shift has the best reward) and needs 5 actions; shifting M
// first frees both others: 4 actions.

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>

#include "pickahead/planning/planner.hpp"
#include "config_schema_checks.hpp"

namespace pickahead {
namespace {

// The abstract state lives in Observation::image_number: bits 0-2 cube present, bits 3-5 cube shifted.
constexpr int all_present = 0b111;

bool present(int state, int cube) { return (state >> cube & 1) != 0; }
bool shifted(int state, int cube) { return (state >> (3 + cube) & 1) != 0; }
bool graspable(int state, int cube) {
  if (!present(state, cube)) return false;
  if (shifted(state, cube)) return true;
  for (const int neighbour : {cube - 1, cube + 1}) {
    if (neighbour >= 0 && neighbour < 3 && present(state, neighbour) && !shifted(state, neighbour)) return false;
  }
  return true;
}

constexpr double shift_reward[3] = {0.8, 0.7, 0.75};  // L, M, R: greedy prefers L
constexpr double grasp_reward = 0.9;

Choice choice_of(Primitive primitive, int cube, double psi) {
  Action action;
  action.primitive = primitive;
  action.pose.x = cube;  // identifies the cube
  return Choice{action, psi, 0.0};
}

int cube_of(const Action& action) { return static_cast<int>(action.pose.x); }

class RowProposer final : public ActionProposer {
 public:
  std::vector<Proposal> propose(const std::vector<Request>& requests, int count) override {
    std::vector<Proposal> proposals;
    for (const Request& r : requests) {
      ++proposed_states;
      const int state = r.state->image_number;
      Proposal p;
      for (int cube = 0; cube < 3; ++cube) {
        if (graspable(state, cube)) p.candidates.push_back({choice_of(Primitive::grasp_025, cube, grasp_reward), grasp_reward});
      }
      for (int cube = 0; cube < 3; ++cube) {
        if (present(state, cube) && !shifted(state, cube)) {
          p.candidates.push_back({choice_of(Primitive::shift_x, cube, shift_reward[cube]), shift_reward[cube]});
        }
      }
      std::stable_sort(p.candidates.begin(), p.candidates.end(),
                       [](const PlanCandidate& a, const PlanCandidate& b) { return a.lower_bound > b.lower_bound; });
      if (p.candidates.size() > static_cast<std::size_t>(count)) p.candidates.resize(static_cast<std::size_t>(count));
      proposals.push_back(std::move(p));
    }
    return proposals;
  }
  bool looks_empty(const Observation& state) const override { return (state.image_number & all_present) == 0; }
  int proposed_states = 0;
};

// Deterministic transitions; a grasp removes its cube when conditioned on a reward of at least 0.5.
class RowModel final : public PlanningModel {
 public:
  std::string name() const override { return "row"; }
  bool simulates_outcomes() const override { return false; }
  std::vector<Result> expand(const std::vector<Request>& requests) override {
    ++calls;
    std::vector<Result> results;
    for (const Request& r : requests) {
      Result result;
      result.state = *r.state;
      const int cube = cube_of(r.choice.action);
      if (refuse_shift_of == cube && !is_grasp(r.choice.action.primitive)) {
        result.refused = true;
        results.push_back(std::move(result));
        continue;
      }
      int& state = result.state.image_number;
      if (is_grasp(r.choice.action.primitive)) {
        if (r.reward >= 0.5) state &= ~(1 << cube);
      } else {
        state |= 1 << (3 + cube);
      }
      result.state.source = ImageSource::predicted;
      ++result.state.steps_since_image;
      results.push_back(std::move(result));
    }
    return results;
  }
  int calls = 0;
  int refuse_shift_of = -1;  // a cube whose shift the model refuses (fingers would hit a wall)
};

Observation row_state() {
  Observation o;
  o.image_number = all_present;
  return o;
}

// The actions of the best path as (primitive is a grasp, cube).
std::vector<std::pair<bool, int>> best_actions(const Plan& plan) {
  std::vector<std::pair<bool, int>> actions;
  for (std::size_t k = 1; k < plan.best_path.size(); ++k) {
    const PlanNode& node = plan.nodes[static_cast<std::size_t>(plan.best_path[k])];
    const PlanNode& parent = plan.nodes[static_cast<std::size_t>(node.parent)];
    const Action& a = parent.actions_tried[static_cast<std::size_t>(node.parent_action)].candidate.choice.action;
    actions.emplace_back(is_grasp(a.primitive), cube_of(a));
  }
  return actions;
}

PlannerConfig row_config(int depth, int branching) {
  PlannerConfig config;
  config.depth = depth;
  config.branching = branching;
  config.candidates = 5;
  config.node_budget = 100000;
  return config;
}

TEST(Planner, FindsTheFourActionPathThatShiftsTheMiddleCubeFirst) {
  RowProposer proposer;
  RowModel model;
  // Branching 5 covers every candidate: the tree is complete and the result does not depend on draws.
  Planner planner(proposer, model, row_config(4, 5));
  std::mt19937_64 rng(1);
  const Plan plan = planner.plan(row_state(), rng);
  const std::vector<std::pair<bool, int>> actions = best_actions(plan);
  ASSERT_EQ(actions.size(), 4u);
  EXPECT_EQ(actions[0], std::make_pair(false, 1));  // shift M
  for (std::size_t k = 1; k < 4; ++k) EXPECT_TRUE(actions[k].first);
  EXPECT_TRUE(plan.nodes[static_cast<std::size_t>(plan.best_path.back())].empty);
  // One shift plus three grasps retried until they succeed.
  EXPECT_NEAR(plan.value, -(1.0 + 3.0 / grasp_reward), 1e-9);
  ASSERT_TRUE(plan.first_choice());
  EXPECT_EQ(cube_of(plan.first_choice()->action), 1);
  EXPECT_EQ(model.calls, plan.levels);  // one batched call per level
}

TEST(Planner, RefusedActionsHaveNoChildrenAndTheTreeStaysConsistent) {
  RowProposer proposer;
  RowModel model;
  model.refuse_shift_of = 0;  // greedy's first choice
  Planner planner(proposer, model, row_config(4, 5));
  std::mt19937_64 rng(1);
  const Plan plan = planner.plan(row_state(), rng);
  const PlanNode& root = plan.nodes.front();
  ASSERT_FALSE(root.actions_tried.empty());
  EXPECT_EQ(cube_of(root.actions_tried.front().candidate.choice.action), 0);
  EXPECT_TRUE(root.actions_tried.front().outcomes.empty());
  EXPECT_EQ(best_actions(plan).front(), std::make_pair(false, 1));
  // Every child is an outcome of the action its index names.
  for (std::size_t n = 1; n < plan.nodes.size(); ++n) {
    const PlanNode& node = plan.nodes[n];
    const auto& outcomes = plan.nodes[static_cast<std::size_t>(node.parent)].actions_tried[static_cast<std::size_t>(node.parent_action)].outcomes;
    EXPECT_NE(std::find(outcomes.begin(), outcomes.end(), static_cast<int>(n)), outcomes.end()) << "node " << n;
  }
}

TEST(Planner, DepthOneIsGreedy) {
  RowProposer proposer;
  RowModel model;
  Planner planner(proposer, model, row_config(1, 3));
  std::mt19937_64 rng(1);
  // No path reaches "empty" in one action and every shift removes nothing: the ranks decide, and the
  // best-ranked candidate (shift L) is always among the children.
  const Plan plan = planner.plan(row_state(), rng);
  ASSERT_TRUE(plan.first_choice());
  EXPECT_EQ(cube_of(plan.first_choice()->action), 0);
  EXPECT_FALSE(is_grasp(plan.first_choice()->action.primitive));
}

TEST(Planner, BranchedOutcomesFindTheSamePathAndWeighTheirChildren) {
  RowProposer proposer;
  RowModel model;
  PlannerConfig config = row_config(4, 5);
  config.outcomes = OutcomeBranching::success_and_failure;
  Planner planner(proposer, model, config);
  std::mt19937_64 rng(1);
  const Plan plan = planner.plan(row_state(), rng);
  const std::vector<std::pair<bool, int>> actions = best_actions(plan);
  ASSERT_FALSE(actions.empty());
  EXPECT_EQ(actions[0], std::make_pair(false, 1));
  for (const PlanNode& node : plan.nodes) {
    for (const PlanNode::Edge& edge : node.actions_tried) {
      double weights = 0.0;
      for (const int c : edge.outcomes) weights += plan.nodes[static_cast<std::size_t>(c)].weight;
      EXPECT_NEAR(weights, 1.0, 1e-12);
      if (is_grasp(edge.candidate.choice.action.primitive)) {
        ASSERT_EQ(edge.outcomes.size(), 2u);
        EXPECT_TRUE(*plan.nodes[static_cast<std::size_t>(edge.outcomes[0])].success);
        EXPECT_NEAR(plan.nodes[static_cast<std::size_t>(edge.outcomes[0])].weight, grasp_reward, 1e-12);
      }
    }
  }
  // Along the best path every grasp succeeds (the more probable outcome).
  for (std::size_t k = 1; k < plan.best_path.size(); ++k) {
    const PlanNode& node = plan.nodes[static_cast<std::size_t>(plan.best_path[k])];
    if (node.success) {
      EXPECT_TRUE(*node.success);
    }
  }
}

TEST(Planner, RespectsTheNodeBudget) {
  for (const int budget : {1, 2, 5, 17, 40}) {
    RowProposer proposer;
    RowModel model;
    PlannerConfig config = row_config(5, 3);
    config.node_budget = budget;
    Planner planner(proposer, model, config);
    std::mt19937_64 rng(3);
    const Plan plan = planner.plan(row_state(), rng);
    EXPECT_LE(plan.nodes.size(), static_cast<std::size_t>(budget)) << "budget " << budget;
    EXPECT_TRUE(plan.budget_exhausted) << "budget " << budget;
    EXPECT_FALSE(plan.best_path.empty());
  }
}

TEST(Planner, DrawsDistinctChildrenAndAlwaysKeepsTheBestCandidate) {
  std::mt19937_64 seeds(7);
  for (int trial = 0; trial < 50; ++trial) {
    RowProposer proposer;
    RowModel model;
    Planner planner(proposer, model, row_config(3, 2));
    std::mt19937_64 rng(seeds());
    const Plan plan = planner.plan(row_state(), rng);
    for (const PlanNode& node : plan.nodes) {
      std::set<int> ranks;
      for (const PlanNode::Edge& edge : node.actions_tried) {
        EXPECT_TRUE(ranks.insert(edge.rank).second) << "a candidate was drawn twice";
      }
      if (!node.actions_tried.empty()) {
        EXPECT_EQ(*ranks.begin(), 0);
      }
      EXPECT_LE(node.actions_tried.size(), 2u);
    }
  }
}

// Two actions of equal value: the better-ranked one is chosen, whichever comes first in the tree.
class TwinProposer final : public ActionProposer {
 public:
  std::vector<Proposal> propose(const std::vector<Request>& requests, int) override {
    std::vector<Proposal> proposals;
    for (const Request& r : requests) {
      Proposal p;
      if (r.state->image_number == all_present) {
        p.candidates.push_back({choice_of(Primitive::grasp_025, 0, grasp_reward), grasp_reward});
        p.candidates.push_back({choice_of(Primitive::grasp_025, 2, grasp_reward), grasp_reward});
      }
      proposals.push_back(std::move(p));
    }
    return proposals;
  }
  bool looks_empty(const Observation&) const override { return false; }
};

TEST(Planner, EqualValuesKeepTheBetterRankedAction) {
  TwinProposer proposer;
  RowModel model;
  for (const PlanObjective objective : {PlanObjective::fewest_actions, PlanObjective::pph, PlanObjective::most_objects}) {
    PlannerConfig config = row_config(2, 2);
    config.objective = objective;
    Planner planner(proposer, model, config);
    std::mt19937_64 rng(1);
    const Plan plan = planner.plan(row_state(), rng);
    ASSERT_EQ(plan.nodes.front().actions_tried.size(), 2u);
    EXPECT_EQ(plan.nodes.front().actions_tried[0].value, plan.nodes.front().actions_tried[1].value);
    EXPECT_EQ(plan.nodes.front().best_action, 0) << to_string(objective);
  }
}

TEST(Planner, PphValuesCountRobotTimeAndImages) {
  RowProposer proposer;
  RowModel model;
  PlannerConfig config = row_config(4, 5);
  config.objective = PlanObjective::pph;
  config.max_predicted_steps = 1;  // an image after every second action
  const RobotTimeModel time;
  Planner planner(proposer, model, config, time);
  std::mt19937_64 rng(1);
  const Plan plan = planner.plan(row_state(), rng);
  const PlanNode& leaf = plan.nodes[static_cast<std::size_t>(plan.best_path.back())];
  double expected_time = 0.0;
  for (std::size_t k = 1; k < plan.best_path.size(); ++k) {
    const PlanNode& node = plan.nodes[static_cast<std::size_t>(plan.best_path[k])];
    const PlanNode& parent = plan.nodes[static_cast<std::size_t>(node.parent)];
    expected_time += time.cost_of(parent.actions_tried[static_cast<std::size_t>(node.parent_action)].candidate.choice.action.primitive);
  }
  EXPECT_EQ(leaf.images, static_cast<int>(plan.best_path.size() - 1) / 2);
  expected_time += leaf.images * time.image_s;
  EXPECT_NEAR(leaf.robot_time_s, expected_time, 1e-9);
  EXPECT_NEAR(plan.value, 3600.0 * leaf.expected_picks / (time.image_s + leaf.robot_time_s), 1e-9);
}

TEST(Planner, AnEmptyRootHasNoAction) {
  RowProposer proposer;
  RowModel model;
  Planner planner(proposer, model, row_config(3, 3));
  Observation empty;
  empty.image_number = 0;
  std::mt19937_64 rng(1);
  const Plan plan = planner.plan(empty, rng);
  EXPECT_FALSE(plan.first_choice());
  EXPECT_TRUE(plan.nodes.front().empty);
  EXPECT_EQ(plan.nodes.size(), 1u);
}

TEST(PlannerConfig, ReadsAndNamesBadFields) {
  PlannerConfig config;
  const nlohmann::json good = {{"depth", 5}, {"branching", 3}, {"objective", "pph"}, {"outcomes", "branch"}};
  ConfigReader reader(good, "planner");
  config.read(reader);
  EXPECT_EQ(config.depth, 5);
  EXPECT_EQ(config.objective, PlanObjective::pph);
  EXPECT_EQ(config.outcomes, OutcomeBranching::success_and_failure);
  PlannerConfig bad;
  const nlohmann::json unknown = {{"objective", "shortest"}};
  ConfigReader wrong(unknown, "planner");
  try {
    bad.read(wrong);
    FAIL() << "an unknown objective was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("planner.objective"), std::string::npos) << e.what();
  }
}

}  // namespace
TEST(PlannerConfig, SchemaReadsBackChecksEveryBoundAndCandidatesNotBelowBranching) {
  PlannerConfig wide;  // every bound of candidates and branching is valid together
  wide.branching = 1;
  wide.candidates = 1000;
  pickahead::test::expect_consistent_schema(PlannerConfig::schema(), wide, "planner");
  try {
    read_config<PlannerConfig>(nlohmann::json::parse(R"({"branching": 4, "candidates": 3})"), "planner");
    FAIL() << "candidates below branching was accepted";
  } catch (const ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("planner.candidates: 3 is fewer than branching = 4"), std::string::npos)
        << error.what();
  }
  // Aliases are read, the canonical names written.
  const PlannerConfig read =
      read_config<PlannerConfig>(nlohmann::json::parse(R"({"objective": "most-objects", "outcomes": "branch"})"), "p");
  EXPECT_EQ(read.objective, PlanObjective::most_objects);
  EXPECT_EQ(read.to_json().at("outcomes"), "success_and_failure");
  EXPECT_FALSE(PlannerConfig{}.to_json().contains("image_above_sigma2")) << "an infinite threshold is left out";
}

}  // namespace pickahead
