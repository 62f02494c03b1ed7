// Planning with the simulator as the model (planning_models.hpp) on the row3 scene: the plan simulates its
// children from saved states, each child is what executing its action does, and the simulation ends
// exactly as it was (its state hash, robot time and objects).
#include <gtest/gtest.h>

#include <random>

#include "pickahead/planning/planning_models.hpp"
#include "pickahead/sim/arranged_scenes.hpp"
#include "pickahead/sim/sim_robot.hpp"
#include "sim_test_util.hpp"

namespace pickahead {
namespace {

using sim::testing::action_at;

// Fixed actions on every state: a narrow grasp of an outer cube, a shift of the middle one, and a wide
// grasp along the row over the middle cube.
class FixedProposer final : public ActionProposer {
 public:
  explicit FixedProposer(std::vector<PlanCandidate> candidates) : candidates_(std::move(candidates)) {}
  std::vector<Proposal> propose(const std::vector<Request>& requests, int count) override {
    std::vector<Proposal> proposals(requests.size());
    for (Proposal& p : proposals) {
      p.candidates = candidates_;
      if (p.candidates.size() > static_cast<std::size_t>(count)) p.candidates.resize(static_cast<std::size_t>(count));
    }
    return proposals;
  }

 private:
  std::vector<PlanCandidate> candidates_;
};

TEST(SimulatorPlanning, RestoresTheSimulationExactlyAndPlansWhatItAllows) {
  sim::SimConfig config;
  config.scene.object_set = std::string(sim::row3_scene_name);
  config.seed = 1;
  sim::SimRobot robot(config);
  const std::vector<sim::ObjectState> cubes = robot.objects();
  ASSERT_EQ(cubes.size(), 3u);
  const sim::ObjectState& middle = cubes[1];
  const double along_row = middle.yaw + 1.5707963267948966;
  const auto candidate = [](const Action& a, double psi) { return PlanCandidate{Choice{a, psi, 0.0}, psi}; };
  FixedProposer proposer({candidate(action_at(robot, 0, cubes[0].x + 0.004, cubes[0].y, along_row, Primitive::grasp_050), 0.9),
                          candidate(action_at(robot, 0, middle.x + 0.005, middle.y, middle.yaw, Primitive::shift_x), 0.8),
                          candidate(action_at(robot, 0, middle.x, middle.y, along_row, Primitive::grasp_086), 0.7)});
  sim::SimRobot& simulation = robot;
  SimulatorPlanningModel model(simulation);
  PlannerConfig planner_config;
  planner_config.depth = 2;
  planner_config.branching = 3;
  planner_config.candidates = 3;
  Planner planner(proposer, model, planner_config, robot.time_model());

  const std::uint64_t hash = robot.state_hash();
  const double time_s = robot.robot_time_s();
  const Observation root = Observation::measured(*robot.ground_truth_image(0), 0, robot.bin(0));
  std::mt19937_64 rng(1);
  const Plan plan = planner.plan(root, rng);
  EXPECT_EQ(robot.state_hash(), hash) << "the plan left the simulation changed";
  EXPECT_EQ(robot.robot_time_s(), time_s);
  EXPECT_EQ(robot.objects_in_bin(0), 3);
  EXPECT_EQ(model.simulated_actions(), 3 + 9);
  ASSERT_TRUE(plan.first_choice());
  EXPECT_EQ(plan.nodes.size(), 1u + 3u + 9u);
  for (const PlanNode& node : plan.nodes) EXPECT_TRUE(node.state.is_measured());
  // The root's value is its best action's, and ties go to the better-ranked action.
  const PlanNode& root_node = plan.nodes.front();
  double best = -1e9;
  int best_rank = -1;
  for (const PlanNode::Edge& e : root_node.actions_tried) {
    if (e.value > best) best = e.value, best_rank = e.rank;
  }
  EXPECT_EQ(plan.value, best);
  EXPECT_EQ(root_node.actions_tried[static_cast<std::size_t>(root_node.best_action)].rank, best_rank);
  // A child is what the simulation does: executing each first action for real gives its outcome and its
  // image bit for bit.
  const std::shared_ptr<const RobotState> start = robot.save_state();
  for (const PlanNode::Edge& e : root_node.actions_tried) {
    ASSERT_EQ(e.outcomes.size(), 1u);
    const PlanNode& child = plan.nodes[static_cast<std::size_t>(e.outcomes.front())];
    const Outcome outcome = robot.execute(e.candidate.choice.action);
    EXPECT_EQ(child.success.value_or(false), is_grasp(e.candidate.choice.action.primitive) && outcome.reward > 0.5);
    EXPECT_EQ(robot.ground_truth_image(0)->data(), child.state.image.data());
    robot.restore_state(*start);
  }
  EXPECT_EQ(robot.state_hash(), hash);
  // The same plan again, from the restored state, is the same plan.
  std::mt19937_64 again(1);
  const Plan second = planner.plan(root, again);
  EXPECT_EQ(second.nodes.size(), plan.nodes.size());
  EXPECT_EQ(second.value, plan.value);
  EXPECT_EQ(robot.state_hash(), hash);
}

}  // namespace
}  // namespace pickahead
