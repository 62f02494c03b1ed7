// The plan tree: built breadth first from the root (Planner::plan), its values backed up from the leaves
// to the root, the best path, and the tree as JSON.
#include "pickahead/planning/planner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

namespace pickahead {

namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// One child to create: which node and action it comes from, and the outcome it assumes.
struct PendingChild {
  int parent = 0;
  int edge = 0;
  double weight = 1.0;
  std::optional<bool> success;  // assumed (branched) grasp outcome; nothing: expected reward or simulated
  double reward_condition = 0.0;
};

bool has_children(const PlanNode& node) {
  return std::any_of(node.actions_tried.begin(), node.actions_tried.end(),
                     [](const PlanNode::Edge& e) { return !e.outcomes.empty(); });
}

// A child's path totals from its parent's, the action that leads to it and its outcome: `simulated` is
// the simulator's reward, else the outcome is the pending child's assumption or the expected reward.
PlanNode child_of(const PlanNode& parent, const PlanCandidate& candidate, const PendingChild& p,
                  std::optional<double> simulated, const PlannerConfig& config, const RobotTimeModel& time) {
  const bool grasp = is_grasp(candidate.choice.action.primitive);
  const double sigma = candidate.choice.estimated_sigma.value_or(0.0);
  const double p_success = std::clamp(candidate.lower_bound, 0.0, 1.0);
  PlanNode child;
  child.parent = p.parent;
  child.parent_action = p.edge;
  child.depth = parent.depth + 1;
  child.weight = p.weight;
  child.images = parent.images;
  child.image_sigma2_level = parent.image_sigma2_level;
  child.robot_time_s = parent.robot_time_s;
  int steps = parent.steps_since_image;
  // The loop would look before an action too uncertain to take on a predicted state.
  if (steps > 0 && sigma * sigma > config.image_above_sigma2 * (child.image_sigma2_level + 1.0)) {
    ++child.images;
    child.image_sigma2_level += 1.0;
    child.robot_time_s += time.image_s;
    steps = 0;
  }
  child.robot_time_s += time.cost_of(candidate.choice.action.primitive);
  child.actions = parent.actions + 1;
  child.expected_picks = parent.expected_picks;
  child.retry_actions = parent.retry_actions;
  if (simulated) {
    const bool success = grasp && *simulated > 0.5;
    if (grasp) child.success = success;
    child.expected_picks += success ? 1.0 : 0.0;
    child.retry_actions += 1.0;
  } else if (p.success) {
    child.success = p.success;
    child.expected_picks += *p.success ? 1.0 : 0.0;
    child.retry_actions += 1.0;
  } else {
    child.expected_picks += grasp ? p_success : 0.0;
    child.retry_actions += grasp ? 1.0 / std::max(p_success, config.min_success_probability) : 1.0;
  }
  // After the action: the loop looks K actions after its image.
  child.steps_since_image = steps + 1;
  if (child.steps_since_image > config.max_predicted_steps) {
    ++child.images;
    child.robot_time_s += time.image_s;
    child.steps_since_image = 0;
  }
  return child;
}

// The objective of a leaf's path (header comment). best_picks: the most expected picks of any leaf.
double leaf_value(const PlanNode& leaf, PlanObjective objective, bool retries, double best_picks,
                  const RobotTimeModel& time) {
  switch (objective) {
    case PlanObjective::fewest_actions: {
      const double actions = retries ? leaf.retry_actions : leaf.actions;
      return leaf.empty ? -actions : -(actions + 1.0 + std::max(0.0, best_picks - leaf.expected_picks));
    }
    case PlanObjective::pph:
      return 3600.0 * leaf.expected_picks / (time.image_s + leaf.robot_time_s);
    case PlanObjective::most_objects:
    default:
      return leaf.expected_picks;
  }
}

// Action values (weighted means over their outcomes) and node values (the best action's; ties keep the
// better-ranked action, which comes first), children before parents: children come later in `nodes`.
void back_up(Plan& plan) {
  for (auto n = plan.nodes.size(); n-- > 0;) {
    PlanNode& node = plan.nodes[n];
    if (!has_children(node)) continue;
    node.best_action = -1;
    for (std::size_t e = 0; e < node.actions_tried.size(); ++e) {
      PlanNode::Edge& edge = node.actions_tried[e];
      double weighted = 0.0, weights = 0.0;
      for (const int c : edge.outcomes) {
        const PlanNode& child = plan.nodes[static_cast<std::size_t>(c)];
        weighted += child.weight * child.value;
        weights += child.weight;
      }
      if (weights <= 0.0) continue;  // every outcome refused
      edge.value = weighted / weights;
      if (node.best_action < 0 || edge.value > node.actions_tried[static_cast<std::size_t>(node.best_action)].value) {
        node.best_action = static_cast<int>(e);
      }
    }
    node.value = node.actions_tried[static_cast<std::size_t>(node.best_action)].value;
  }
  plan.value = plan.nodes.front().value;
}

// Root to leaf along the best actions, taking each action's most probable outcome (ties: the first, which
// is the success of a branched grasp).
std::vector<int> best_path(const Plan& plan) {
  std::vector<int> path;
  for (int n = 0;;) {
    path.push_back(n);
    const PlanNode& node = plan.nodes[static_cast<std::size_t>(n)];
    if (node.best_action < 0) return path;
    const PlanNode::Edge& edge = node.actions_tried[static_cast<std::size_t>(node.best_action)];
    int most_probable = edge.outcomes.front();
    for (const int c : edge.outcomes) {
      if (plan.nodes[static_cast<std::size_t>(c)].weight > plan.nodes[static_cast<std::size_t>(most_probable)].weight) {
        most_probable = c;
      }
    }
    n = most_probable;
  }
}

}  // namespace

const PlanCandidate* Plan::first_candidate() const {
  if (nodes.empty() || nodes.front().best_action < 0) return nullptr;
  return &nodes.front().actions_tried[static_cast<std::size_t>(nodes.front().best_action)].candidate;
}

std::optional<Choice> Plan::first_choice() const {
  const PlanCandidate* first = first_candidate();
  if (first == nullptr) return std::nullopt;
  return first->choice;
}

nlohmann::json Plan::to_json() const {
  nlohmann::json path = nlohmann::json::array();
  for (std::size_t k = 1; k < best_path.size(); ++k) {
    const PlanNode& node = nodes[static_cast<std::size_t>(best_path[k])];
    const PlanNode& parent = nodes[static_cast<std::size_t>(node.parent)];
    const PlanNode::Edge& edge = parent.actions_tried[static_cast<std::size_t>(node.parent_action)];
    const Action& a = edge.candidate.choice.action;
    nlohmann::json step = {{"primitive", to_string(a.primitive)},
                           {"x_m", a.pose.x},
                           {"y_m", a.pose.y},
                           {"z_m", a.pose.z},
                           {"yaw_rad", a.pose.a},
                           {"rank", edge.rank},
                           {"psi", edge.candidate.choice.estimated_reward.value_or(0.0)},
                           {"sigma_a", edge.candidate.choice.estimated_sigma.value_or(0.0)},
                           {"lower_bound", edge.candidate.lower_bound},
                           {"action_value", edge.value},
                           {"outcome_weight", node.weight},
                           {"expected_picks", node.expected_picks},
                           {"images", node.images},
                           {"empty", node.empty}};
    if (node.success) step["success"] = *node.success;
    path.push_back(step);
  }
  int leaves = 0;
  for (const PlanNode& n : nodes) leaves += has_children(n) ? 0 : 1;
  return {{"value", value},
          {"nodes", nodes.size()},
          {"leaves", leaves},
          {"levels", levels},
          {"budget_exhausted", budget_exhausted},
          {"plan_time_s", plan_time_s},
          {"propose_time_s", propose_time_s},
          {"expand_time_s", expand_time_s},
          {"best_path", path}};
}

Planner::Planner(ActionProposer& proposer, PlanningModel& model, PlannerConfig config, RobotTimeModel time)
    : proposer_(proposer), model_(model), config_(config), time_(time) {
  if (config_.depth < 1 || config_.branching < 1 || config_.candidates < config_.branching || config_.node_budget < 1) {
    throw std::invalid_argument("Planner: depth " + std::to_string(config_.depth) + ", branching " +
                                std::to_string(config_.branching) + ", candidates " + std::to_string(config_.candidates) +
                                ", node budget " + std::to_string(config_.node_budget) +
                                ": depth, branching and budget must be >= 1 and candidates >= branching");
  }
}

Plan Planner::plan(const Observation& root, std::mt19937_64& rng) {
  const auto start = std::chrono::steady_clock::now();
  const bool simulated = model_.simulates_outcomes();
  const bool branched = !simulated && config_.outcomes == OutcomeBranching::success_and_failure;
  const auto budget = static_cast<std::size_t>(config_.node_budget);
  Plan plan;
  PlanNode root_node;
  root_node.state = root;
  root_node.world = model_.root_world();
  root_node.steps_since_image = root.steps_since_image;
  plan.nodes.push_back(std::move(root_node));

  std::vector<int> frontier{0};
  for (int level = 0; level < config_.depth && !frontier.empty(); ++level) {
    // The policy's candidates on every state of the level.
    std::vector<ActionProposer::Request> proposal_requests;
    for (const int n : frontier) {
      const PlanNode& node = plan.nodes[static_cast<std::size_t>(n)];
      const ProposalMemo* parent_memo =
          node.parent >= 0 ? plan.nodes[static_cast<std::size_t>(node.parent)].memo.get() : nullptr;
      proposal_requests.push_back({&node.state, parent_memo});
    }
    const auto propose_start = std::chrono::steady_clock::now();
    std::vector<ActionProposer::Proposal> proposals = proposer_.propose(proposal_requests, config_.candidates);
    plan.propose_time_s += seconds_since(propose_start);
    if (proposals.size() != frontier.size()) {
      throw std::logic_error("ActionProposer returned " + std::to_string(proposals.size()) + " proposals for " +
                             std::to_string(frontier.size()) + " states");
    }
    // The parents' memos are no longer needed once their children have proposed.
    for (const int n : frontier) {
      const int parent = plan.nodes[static_cast<std::size_t>(n)].parent;
      if (parent >= 0) plan.nodes[static_cast<std::size_t>(parent)].memo.reset();
    }

    // Actions per node: the best, and the others drawn without replacement; children within the budget.
    std::vector<PendingChild> pending;
    for (std::size_t f = 0; f < frontier.size(); ++f) {
      PlanNode& node = plan.nodes[static_cast<std::size_t>(frontier[f])];
      node.memo = std::move(proposals[f].memo);
      std::vector<PlanCandidate>& candidates = proposals[f].candidates;
      std::erase_if(candidates, [&](const PlanCandidate& c) { return c.lower_bound < config_.empty_below_lower_bound; });
      if (candidates.empty()) {
        node.empty = true;
        continue;
      }
      node.expanded = true;
      std::vector<int> ranks{0};
      if (candidates.size() > 1 && config_.branching > 1) {
        std::vector<int> others;
        for (int r = 1; r < static_cast<int>(candidates.size()); ++r) others.push_back(r);
        std::sample(others.begin(), others.end(), std::back_inserter(ranks),
                    static_cast<std::size_t>(config_.branching - 1), rng);
      }
      for (const int rank : ranks) {
        const PlanCandidate& c = candidates[static_cast<std::size_t>(rank)];
        const bool grasp = is_grasp(c.choice.action.primitive);
        const double psi = c.choice.estimated_reward.value_or(c.lower_bound);
        std::vector<PendingChild> outcomes;
        const int edge = static_cast<int>(node.actions_tried.size());
        if (branched && grasp) {
          const double p = std::clamp(c.lower_bound, 0.0, 1.0);
          if (p > 0.0) outcomes.push_back({frontier[f], edge, p, true, 1.0});
          if (p < 1.0) outcomes.push_back({frontier[f], edge, 1.0 - p, false, 0.0});
        } else {
          outcomes.push_back({frontier[f], edge, 1.0, std::nullopt, psi});
        }
        if (plan.nodes.size() + pending.size() + outcomes.size() > budget) {
          plan.budget_exhausted = true;
          break;
        }
        node.actions_tried.push_back({c, rank, {}, -std::numeric_limits<double>::infinity()});
        pending.insert(pending.end(), outcomes.begin(), outcomes.end());
      }
      if (node.actions_tried.empty()) node.expanded = false;
      if (plan.budget_exhausted) break;
    }
    if (pending.empty()) break;
    ++plan.levels;

    // The model on every child of the level.
    std::vector<PlanningModel::Request> model_requests;
    for (const PendingChild& p : pending) {
      const PlanNode& parent = plan.nodes[static_cast<std::size_t>(p.parent)];
      const PlanNode::Edge& edge = parent.actions_tried[static_cast<std::size_t>(p.edge)];
      model_requests.push_back({&parent.state, parent.world.get(), edge.candidate.choice, p.reward_condition,
                                level + 1 < config_.depth});
    }
    const auto expand_start = std::chrono::steady_clock::now();
    std::vector<PlanningModel::Result> results = model_.expand(model_requests);
    plan.expand_time_s += seconds_since(expand_start);
    if (results.size() != pending.size()) {
      throw std::logic_error("PlanningModel returned " + std::to_string(results.size()) + " states for " +
                             std::to_string(pending.size()) + " requests");
    }

    std::vector<int> next;
    for (std::size_t k = 0; k < pending.size(); ++k) {
      if (results[k].refused) continue;
      const PendingChild& p = pending[k];
      const PlanNode& parent = plan.nodes[static_cast<std::size_t>(p.parent)];
      PlanNode child = child_of(parent, parent.actions_tried[static_cast<std::size_t>(p.edge)].candidate, p,
                                simulated ? results[k].reward : std::nullopt, config_, time_);
      child.state = std::move(results[k].state);
      child.world = std::move(results[k].world);
      const int index = static_cast<int>(plan.nodes.size());
      plan.nodes[static_cast<std::size_t>(p.parent)].actions_tried[static_cast<std::size_t>(p.edge)].outcomes.push_back(index);
      plan.nodes.push_back(std::move(child));  // `parent` is invalid from here
      next.push_back(index);
    }
    frontier = std::move(next);
    if (plan.budget_exhausted) break;
  }
  for (PlanNode& node : plan.nodes) node.memo.reset();

  // Leaves: predicted empty by the proposer, or (unexpanded) when the heightmap shows nothing.
  double best_picks = 0.0;
  for (PlanNode& node : plan.nodes) {
    if (has_children(node)) continue;
    if (!node.empty && !node.expanded) node.empty = proposer_.looks_empty(node.state);
    best_picks = std::max(best_picks, node.expected_picks);
  }
  const bool retries = !simulated && !branched;  // 1 / p per grasp on expected-reward trees
  for (PlanNode& node : plan.nodes) {
    if (!has_children(node)) node.value = leaf_value(node, config_.objective, retries, best_picks, time_);
  }
  back_up(plan);
  plan.best_path = best_path(plan);
  model_.finish();
  plan.plan_time_s = seconds_since(start);
  return plan;
}

}  // namespace pickahead
