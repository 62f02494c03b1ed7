#pragma once
// Planning ahead over predicted states (paper III-E, end; IV-D): a breadth-first tree search over the
// policy's candidates and a model of what an action does. LibTorch-free header: M and T come in through
// the ActionProposer and PlanningModel interfaces (planning_models.hpp has the learned ones and the
// simulator).
//
// The tree. Each node is a state (a measured or predicted image with its Sigma^2). Its actions are
// `branching` of the proposer's `candidates` best actions by the lower confidence bound psi - alpha sigma_a
// (distinct actions: the proposer suppresses near-duplicates): the best one always, the others drawn
// uniformly without replacement, so that the tree holds the greedy path and diverse alternatives. Each
// action leads to one child per outcome: with T conditioned on M's psi (OutcomeBranching::expected_reward,
// the paper) one child; with OutcomeBranching::success_and_failure a grasp has a success child (weight p)
// and a failure child (1 - p), each predicted with that reward; the simulator gives the one outcome it
// simulates. Levels are expanded one at a time, all of a level's children in one call of the model and
// of the proposer (batched), until `depth` or the node budget.
//
// Values. A grasp's chance p is its lower confidence bound clamped to [0, 1] (the estimate discounted by
// its uncertainty). Along a path the planner adds expected picks (p per grasp; 1 or 0 on a branch whose
// outcome is given), actions, and robot time (eq. 9's model: t_G, t_S, and an image t_I where the path
// would have to look: an action whose sigma_a^2 passes the image threshold, or a state K actions after its
// image; the path goes on, its later values discounted by their larger sigma_a, instead of stopping).
// A state is "predicted empty" when no candidate's lower bound reaches the empty threshold (a leaf: the
// heightmap shows no object above the floor). The objective scores each leaf's path; an action's value is
// the weighted mean over its outcomes' values, a node's value the best of its actions' (ties go to the
// higher-ranked action, so equal values never overwrite a better-ranked one).
//
// Objectives:
//  - fewest_actions: minus the expected actions to empty the bin. A path that empties costs its shifts
//    plus 1/p per grasp (retrying until it succeeds) on an expected-reward tree, 1 per action when outcomes
//    are branched (the failure branch retries by itself). A path that does not reach "empty" costs one
//    more action, plus one per object fewer than the path that removes the most.
//  - pph: expected picks per hour of robot time over the path (its first image included).
//  - most_objects: expected picks.

#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pickahead/agent/observation.hpp"
#include "pickahead/agent/policy.hpp"
#include "pickahead/core/config_schema.hpp"
#include "pickahead/robot/robot.hpp"

namespace pickahead {

enum class PlanObjective : std::uint8_t { fewest_actions, pph, most_objects };
// T's condition inside the tree (header comment).
enum class OutcomeBranching : std::uint8_t { expected_reward, success_and_failure };

const NamedValues<PlanObjective>& plan_objective_names();
const NamedValues<OutcomeBranching>& outcome_branching_names();
std::string to_string(PlanObjective objective);
std::string to_string(OutcomeBranching branching);
// Throw std::invalid_argument naming the value and the known names.
PlanObjective plan_objective_from_string(const std::string& name);
OutcomeBranching outcome_branching_from_string(const std::string& name);

struct PlannerConfig {
  int depth = 4;          // D: actions ahead of the root
  int branching = 3;      // b: actions per node
  int candidates = 5;     // N: the actions are drawn from the N best by lower bound (the paper's 5)
  int node_budget = 400;  // nodes in the tree, root included (depth 4, b 3: 121 nodes; depth 5: 364)
  PlanObjective objective = PlanObjective::fewest_actions;
  OutcomeBranching outcomes = OutcomeBranching::expected_reward;
  // Predicted empty: no candidate's lower bound reaches this (the policy's empty_below_reward). Candidates
  // below it are not tried.
  double empty_below_lower_bound = 0.3;
  // A path pays an image where an action's sigma_a^2 passes this (times the images it paid already, as
  // Sigma^2 keeps growing in the tree where a real image would reset it), or K actions after its last one.
  double image_above_sigma2 = std::numeric_limits<double>::infinity();
  int max_predicted_steps = 1000000;  // K
  // 1 / p of a grasp is at most 1 / min_success_probability (fewest_actions on an expected-reward tree).
  double min_success_probability = 0.05;

  static const ConfigSchema<PlannerConfig>& schema();  // every field with its JSON name, range and comment
  void read(ConfigReader& reader);
  nlohmann::json to_json() const;
};

// One action the proposer offers on a state.
struct PlanCandidate {
  Choice choice;             // the action, psi and sigma_a
  double lower_bound = 0.0;  // psi - alpha sigma_a
};

// What the proposer keeps of a state to propose on its children cheaply (e.g. M's reward maps).
class ProposalMemo {
 public:
  virtual ~ProposalMemo() = default;
};

// The policy side of the tree (M): the best distinct candidates of states.
class ActionProposer {
 public:
  struct Request {
    const Observation* state = nullptr;
    const ProposalMemo* parent = nullptr;  // the memo of the state this one was predicted from, or null
  };
  struct Proposal {
    std::vector<PlanCandidate> candidates;  // best lower bound first, at most `count`
    std::shared_ptr<const ProposalMemo> memo;
  };
  virtual ~ActionProposer() = default;
  // Up to `count` candidates of each state, in one call (a level of the tree).
  virtual std::vector<Proposal> propose(const std::vector<Request>& requests, int count) = 0;
  // Whether a state the planner did not propose on (a leaf) shows an empty bin: by default its heightmap
  // (bin_looks_empty).
  virtual bool looks_empty(const Observation& state) const { return bin_looks_empty(state.image, state.bin_geometry); }
  // What became of an executed action (e.g. failed grasps not to propose again), and a new scene.
  virtual void observe(const Action& /*action*/, const Outcome& /*outcome*/) {}
  virtual void reset() {}
};

// The model side of the tree (T, or the simulator): the state after an action.
class PlanningModel {
 public:
  struct Request {
    const Observation* state = nullptr;
    const RobotState* world = nullptr;  // the simulator's state of `state` (null for T)
    Choice choice;
    double reward = 0.0;  // the outcome to predict (T); the simulator simulates its own
    // False for a leaf: its state is only looked at (empty or not, pictures), never planned on, so T's
    // variance there needs no more than the fewest samples.
    bool planned_on = true;
  };
  struct Result {
    Observation state;
    std::shared_ptr<const RobotState> world;
    std::optional<double> reward;  // the simulated outcome (the simulator), nothing for T
    bool refused = false;          // the action could not be executed (the child is dropped)
  };
  virtual ~PlanningModel() = default;
  virtual std::string name() const = 0;
  // True when results carry the outcome (the simulator): the planner does not assume one.
  virtual bool simulates_outcomes() const = 0;
  // The world state of the root (the simulator's current state), or null.
  virtual std::shared_ptr<const RobotState> root_world() { return nullptr; }
  // The children of a level, in one call.
  virtual std::vector<Result> expand(const std::vector<Request>& requests) = 0;
  // Called when the plan is made (the simulator goes back to its root state).
  virtual void finish() {}
};

struct PlanNode {
  int parent = -1;         // index in Plan::nodes; -1 at the root
  int parent_action = -1;  // index into the parent's actions
  int depth = 0;
  Observation state;
  std::shared_ptr<const RobotState> world;
  std::shared_ptr<const ProposalMemo> memo;
  double weight = 1.0;     // probability of this outcome of the parent's action
  std::optional<bool> success;  // the grasp outcome this node assumes (branched) or was simulated
  // Path totals from the root to here.
  double expected_picks = 0.0;
  double retry_actions = 0.0;  // actions with 1 / p per grasp (fewest_actions on expected-reward trees)
  int actions = 0;
  int images = 0;              // images the path pays after the root's
  int steps_since_image = 0;
  double robot_time_s = 0.0;   // of the actions and images after the root's image
  double image_sigma2_level = 0.0;  // sigma_a^2 threshold multiplier of the next paid image
  bool empty = false;          // predicted empty
  bool expanded = false;       // its actions were tried
  double value = 0.0;          // backed up (header comment)

  struct Edge {
    PlanCandidate candidate;
    int rank = 0;                 // among the proposer's candidates (0: best lower bound)
    std::vector<int> outcomes;    // child node indices
    double value = -std::numeric_limits<double>::infinity();
  };
  std::vector<Edge> actions_tried;
  int best_action = -1;  // index into actions_tried, -1 for a leaf
};

struct Plan {
  std::vector<PlanNode> nodes;  // nodes[0] is the root
  // Root to leaf along the best actions, taking each action's most probable outcome (ties: success).
  std::vector<int> best_path;
  double value = 0.0;          // of the root
  double plan_time_s = 0.0;    // wall time of plan()
  double propose_time_s = 0.0; // of it in the proposer (M's maps and sigma_a)
  double expand_time_s = 0.0;  // of it in the model (T, or the simulator)
  int levels = 0;              // levels expanded
  bool budget_exhausted = false;

  // The first action of the best path; nothing when the root is predicted empty or has no action.
  std::optional<Choice> first_choice() const;
  const PlanCandidate* first_candidate() const;
  // Summary and the best path (actions, psi, sigma_a, values), without images.
  nlohmann::json to_json() const;
};

class Planner {
 public:
  Planner(ActionProposer& proposer, PlanningModel& model, PlannerConfig config, RobotTimeModel time = {});
  const PlannerConfig& config() const { return config_; }
  PlannerConfig& config() { return config_; }
  ActionProposer& proposer() { return proposer_; }
  // The tree from `root` (breadth first, header comment); rng draws the actions beyond the best.
  Plan plan(const Observation& root, std::mt19937_64& rng);

 private:
  ActionProposer& proposer_;
  PlanningModel& model_;
  PlannerConfig config_;
  RobotTimeModel time_;
};

// Receding horizon: plans from every state it is asked to decide on and returns the best path's first
// action, for the acting loop (which measures or predicts the next state by its own rule).
class PlanningPolicy final : public Policy {
 public:
  PlanningPolicy(std::string name, Planner& planner) : name_(std::move(name)), planner_(planner) {}
  std::string name() const override { return name_; }
  std::optional<Choice> decide(const Observation& observation, std::mt19937_64& rng) override;
  void observe(const Action& action, const Outcome& outcome) override;
  void reset() override;
  const std::optional<Plan>& last_plan() const { return last_plan_; }
  // Plans made and their wall time since reset.
  int plans() const { return plans_; }
  double plan_time_s() const { return plan_time_s_; }

 private:
  std::string name_;
  Planner& planner_;
  std::optional<Plan> last_plan_;
  int plans_ = 0;
  double plan_time_s_ = 0.0;
};

}  // namespace pickahead
