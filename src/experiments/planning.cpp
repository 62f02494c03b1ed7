#include "pickahead/experiments/planning.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "depth_difference.hpp"
#include "pickahead/agent/acting_loop.hpp"
#include "pickahead/planning/planning_models.hpp"
#include "pickahead/image/colormap.hpp"

namespace pickahead {

namespace {

using Rgb = std::array<std::uint8_t, 3>;
constexpr Rgb grasp_colour{40, 220, 40};
constexpr Rgb shift_colour{230, 40, 230};

void put_pixel(RgbImage& picture, int u, int v, const Rgb& colour) {
  if (u < 0 || v < 0 || u >= picture.width || v >= picture.height) return;
  const auto offset = 3 * (static_cast<std::size_t>(v) * static_cast<std::size_t>(picture.width) + static_cast<std::size_t>(u));
  std::copy(colour.begin(), colour.end(), picture.rgb.begin() + static_cast<std::ptrdiff_t>(offset));
}

// A line between two world points (x, y) on a picture of `image`, one pixel wide, with 3 x 3 ends.
void draw_world_line(RgbImage& picture, const OrthographicImage& image, double x0, double y0, double x1, double y1,
                     const Rgb& colour) {
  double u0, v0, u1, v1;
  image.pixel_of_point(image.world_to_image(x0, y0), u0, v0);
  image.pixel_of_point(image.world_to_image(x1, y1), u1, v1);
  const int steps = std::max(1, static_cast<int>(std::ceil(std::max(std::abs(u1 - u0), std::abs(v1 - v0)))));
  for (int s = 0; s <= steps; ++s) {
    const double t = static_cast<double>(s) / steps;
    put_pixel(picture, static_cast<int>(std::lround(u0 + t * (u1 - u0))), static_cast<int>(std::lround(v0 + t * (v1 - v0))),
              colour);
  }
  for (const auto& [u, v] : {std::pair{u0, v0}, std::pair{u1, v1}}) {
    for (int du = -1; du <= 1; ++du) {
      for (int dv = -1; dv <= 1; ++dv) put_pixel(picture, static_cast<int>(std::lround(u)) + du, static_cast<int>(std::lround(v)) + dv, colour);
    }
  }
}

// A grasp as the line its jaws close along (pre-shaped opening), a shift as its motion.
void draw_action(RgbImage& picture, const OrthographicImage& image, const Action& action) {
  const double c = std::cos(action.pose.a), s = std::sin(action.pose.a);
  if (is_grasp(action.primitive)) {
    const double half = pre_shaped_opening_m(action.primitive) / 2;
    draw_world_line(picture, image, action.pose.x - half * c, action.pose.y - half * s, action.pose.x + half * c,
                    action.pose.y + half * s, grasp_colour);
    return;
  }
  // shift_x moves along the gripper's +x axis, shift_y along +y.
  const double dx = action.primitive == Primitive::shift_x ? c : -s;
  const double dy = action.primitive == Primitive::shift_x ? s : c;
  draw_world_line(picture, image, action.pose.x, action.pose.y, action.pose.x + shift_distance_m * dx,
                  action.pose.y + shift_distance_m * dy, shift_colour);
}

const PlanNode::Edge& edge_into(const Plan& plan, int node) {
  const PlanNode& n = plan.nodes[static_cast<std::size_t>(node)];
  return plan.nodes[static_cast<std::size_t>(n.parent)].actions_tried[static_cast<std::size_t>(n.parent_action)];
}

// Times every decision of a policy.
class TimedPolicy final : public Policy {
 public:
  explicit TimedPolicy(Policy& policy) : policy_(policy) {}
  std::string name() const override { return policy_.name(); }
  std::optional<Choice> decide(const Observation& observation, std::mt19937_64& rng) override {
    const auto start = std::chrono::steady_clock::now();
    auto choice = policy_.decide(observation, rng);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    ++decisions;
    return choice;
  }
  void observe(const Action& action, const Outcome& outcome) override { policy_.observe(action, outcome); }
  void reset() override { policy_.reset(); }
  double seconds = 0.0;
  int decisions = 0;

 private:
  Policy& policy_;
};

class SequenceRecorder final : public LoopObserver {
 public:
  explicit SequenceRecorder(PlanningEpisode& episode) : episode_(episode) {}
  void on_step(const Step& step) override {
    if (is_grasp(step.choice.action.primitive)) {
      ++episode_.grasps;
      episode_.sequence.push_back(step.outcome.reward > 0.5 ? "grasp+" : "grasp-");
    } else {
      ++episode_.shifts;
      episode_.sequence.push_back("shift");
    }
  }

 private:
  PlanningEpisode& episode_;
};

}  // namespace

const NamedValues<PlanningVariant>& planning_variant_names() {
  static const NamedValues<PlanningVariant> names("planning variant", {{PlanningVariant::greedy, "greedy"},
                                                                       {PlanningVariant::transition, "planned"},
                                                                       {PlanningVariant::simulator, "simulator"}});
  return names;
}

std::string to_string(PlanningVariant variant) { return planning_variant_names().name(variant); }

PlanSequence plan_and_compare(Robot& robot, Planner& planner, int bin, std::mt19937_64& rng) {
  PlanSequence sequence;
  const Observation root = Observation::measured(robot.take_image(bin), bin, robot.bin(bin), 1);
  sequence.plan = planner.plan(root, rng);
  const std::shared_ptr<const RobotState> saved = robot.save_state();
  if (saved == nullptr) return sequence;  // a real robot: nothing to compare with
  const auto truth = [&] {
    std::optional<OrthographicImage> image = robot.ground_truth_image(bin);
    if (!image) throw std::logic_error("plan_and_compare: a robot that saves states but has no ground-truth image");
    return std::move(*image);
  };
  sequence.truths.push_back(truth());
  for (std::size_t k = 1; k < sequence.plan.best_path.size(); ++k) {
    const Outcome outcome = robot.execute(edge_into(sequence.plan, sequence.plan.best_path[k]).candidate.choice.action);
    sequence.true_rewards.push_back(outcome.reward);
    sequence.truths.push_back(truth());
  }
  robot.restore_state(*saved);
  return sequence;
}

RgbImage PlanSequence::picture() const {
  const std::vector<int>& path = plan.best_path;
  if (path.empty()) return {};
  double max_sigma = 1e-6;
  for (const int n : path) max_sigma = std::max(max_sigma, std::sqrt(plan.nodes[static_cast<std::size_t>(n)].state.max_variance_m2()));
  std::vector<RgbImage> columns;
  for (std::size_t k = 0; k < path.size(); ++k) {
    const Observation& state = plan.nodes[static_cast<std::size_t>(path[k])].state;
    const int w = state.image.width(), h = state.image.height();
    RgbImage predicted = depth_to_grey(state.image);
    const bool has_truth = k < truths.size();
    RgbImage truth = has_truth ? depth_to_grey(truths[k]) : RgbImage{w, h, std::vector<std::uint8_t>(3 * static_cast<std::size_t>(w) * h, 0)};
    if (k + 1 < path.size()) {
      const Action& action = edge_into(plan, path[k + 1]).candidate.choice.action;
      draw_action(predicted, state.image, action);
      if (has_truth) draw_action(truth, truths[k], action);
    }
    const std::vector<float> error =
        has_truth ? abs_depth_difference_m(truths[k], state.image) : std::vector<float>(static_cast<std::size_t>(w) * h, 0.0f);
    std::vector<float> sigma(state.variance_m2.size(), 0.0f);
    std::transform(state.variance_m2.begin(), state.variance_m2.end(), sigma.begin(), [](float v) { return std::sqrt(v); });
    if (sigma.empty()) sigma.assign(static_cast<std::size_t>(w) * h, 0.0f);
    columns.push_back(vconcat({predicted, truth, colorize(error, w, h, 0.0, difference_picture_max_m),
                               colorize(sigma, w, h, 0.0, max_sigma)}));
  }
  return hconcat(columns, 4);
}

nlohmann::json PlanSequence::to_json() const {
  nlohmann::json j = plan.to_json();
  nlohmann::json errors = nlohmann::json::array();
  for (std::size_t k = 0; k < truths.size() && k < plan.best_path.size(); ++k) {
    errors.push_back(mean_abs_difference_mm(plan.nodes[static_cast<std::size_t>(plan.best_path[k])].state.image, truths[k]));
  }
  j["l1_mm_predicted_vs_true"] = errors;
  j["true_rewards"] = true_rewards;
  return j;
}

nlohmann::json PlanningEpisode::to_json() const {
  return {{"seed", seed},       {"actions", actions},     {"grasps", grasps},
          {"shifts", shifts},   {"images", images},       {"emptied", emptied},
          {"decisions", decisions}, {"plan_time_s", plan_time_s}, {"sequence", sequence}};
}

PlanningEpisode PlanningEpisode::from_json(const nlohmann::json& j) {
  PlanningEpisode e;
  e.seed = j.at("seed").get<std::uint64_t>();
  e.actions = j.at("actions").get<int>();
  e.grasps = j.at("grasps").get<int>();
  e.shifts = j.at("shifts").get<int>();
  e.images = j.at("images").get<int>();
  e.emptied = j.at("emptied").get<bool>();
  e.decisions = j.at("decisions").get<int>();
  e.plan_time_s = j.at("plan_time_s").get<double>();
  e.sequence = j.at("sequence").get<std::vector<std::string>>();
  return e;
}

stats::MeanStderr PlanningVariantResult::emptied_actions() const {
  std::vector<double> actions;
  for (const auto& e : episodes) {
    if (e.emptied) actions.push_back(e.actions);
  }
  return stats::mean_stderr(actions);
}

double PlanningVariantResult::mean_actions() const { return emptied_actions().mean; }

double PlanningVariantResult::mean_actions_stderr() const { return emptied_actions().stderr_; }

double PlanningVariantResult::success_rate() const {
  if (episodes.empty()) return 0.0;
  const auto emptied = std::count_if(episodes.begin(), episodes.end(), [](const PlanningEpisode& e) { return e.emptied; });
  return static_cast<double>(emptied) / static_cast<double>(episodes.size());
}

double PlanningVariantResult::plan_time_per_decision_s() const {
  double seconds = 0.0;
  int decisions = 0;
  for (const auto& e : episodes) {
    seconds += e.plan_time_s;
    decisions += e.decisions;
  }
  return decisions > 0 ? seconds / decisions : 0.0;
}

nlohmann::json PlanningVariantResult::action_histogram() const {
  std::map<std::string, int> counts;
  for (const auto& e : episodes) ++counts[e.emptied ? std::to_string(e.actions) : "failed"];
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [k, v] : counts) j[k] = v;
  return j;
}

nlohmann::json PlanningVariantResult::to_json() const {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& e : episodes) list.push_back(e.to_json());
  return {{"mean_actions", mean_actions()},
          {"mean_actions_stderr", mean_actions_stderr()},
          {"success_rate", success_rate()},
          {"episodes", episodes.size()},
          {"plan_time_s", plan_time_per_decision_s()},
          {"action_counts", action_histogram()},
          {"runs", list}};
}

nlohmann::json PlanningExperimentResult::to_json() const {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& v : variants) j[to_string(v.variant)] = v.to_json();
  return j;
}

std::string PlanningExperimentResult::table() const {
  std::ostringstream out;
  char line[256];
  std::snprintf(line, sizeof line, "| %-10s | %8s | %-13s | %-11s | %-16s | %s\n", "variant", "episodes",
                "actions", "success %", "plan time / dec.", "action counts");
  out << line << "|------------|----------|---------------|-------------|------------------|--------------\n";
  for (const auto& v : variants) {
    std::snprintf(line, sizeof line, "| %-10s | %8zu | %5.2f +- %4.2f | %11.1f | %14.2f s | %s\n",
                  to_string(v.variant).c_str(), v.episodes.size(), v.mean_actions(), v.mean_actions_stderr(),
                  100.0 * v.success_rate(), v.plan_time_per_decision_s(), v.action_histogram().dump().c_str());
    out << line;
  }
  return out.str();
}

PlanningEpisode run_planning_episode(const RobotFactory& robots, std::uint64_t seed, PlanningVariant variant,
                                     const ManipulationModelHandle& manipulation, const PlanningExperimentConfig& config) {
  const std::unique_ptr<Robot> robot = robots.make(seed);
  std::mt19937_64 rng(seed ^ 0x5bd1e995ULL);
  // The policy of the variant.
  std::unique_ptr<Policy> inner;
  std::unique_ptr<PlanningSetup> setup;
  if (variant == PlanningVariant::greedy) {
    inner = std::make_unique<LearnedPolicy>(manipulation, config.policy);
  } else {
    const bool with_t = variant == PlanningVariant::transition;
    std::optional<PlanningTransition> transition;
    if (with_t) transition = PlanningTransition{config.prediction.transition, config.prediction.samples, config.prediction.seed ^ seed};
    setup = std::make_unique<PlanningSetup>(manipulation, config.policy, transition, *robot,
                                            with_t ? config.planner : config.simulator_planner, config.spread);
    inner = std::make_unique<PlanningPolicy>(to_string(variant), setup->planner());
  }
  TimedPolicy policy(*inner);

  PlanningEpisode episode;
  episode.seed = seed;
  SequenceRecorder recorder(episode);
  LoopSettings settings;
  settings.bins = {0};
  settings.max_actions = config.max_actions;
  std::unique_ptr<ObservationPredictor> state_predictor;
  if (config.predict_between_images) {
    state_predictor = make_state_predictor(config.prediction, seed);
    settings.image_above_sigma2 = config.prediction.sigma_image2;
  }
  const LoopResult result = run_acting_loop(*robot, policy, settings, rng, &recorder, state_predictor.get());
  episode.actions = result.actions;
  episode.images = result.images;
  episode.decisions = policy.decisions;
  episode.plan_time_s = policy.seconds;
  const std::optional<OrthographicImage> truth = robot->ground_truth_image(0);
  // Without a ground truth (a real robot) the loop's own verdict: it stopped on an empty image.
  episode.emptied = truth ? bin_looks_empty(*truth, robot->bin(0)) : result.actions < config.max_actions;
  return episode;
}

PlanningExperimentResult run_planning_experiment(const RobotFactory& robots, const ManipulationModelHandle& manipulation,
                                                 const PlanningExperimentConfig& config, const PlanningProgress& progress) {
  PlanningExperimentResult result;
  const std::pair<PlanningVariant, int> variants[] = {{PlanningVariant::greedy, config.episodes_greedy},
                                                      {PlanningVariant::transition, config.episodes_transition},
                                                      {PlanningVariant::simulator, config.episodes_simulator}};
  for (const auto& [variant, episodes] : variants) {
    if (episodes <= 0) continue;
    PlanningVariantResult v;
    v.variant = variant;
    for (int k = 0; k < episodes; ++k) {
      const std::uint64_t seed = config.seed + static_cast<std::uint64_t>(k);
      std::optional<PlanningEpisode> kept = config.finished ? config.finished(variant, seed) : std::nullopt;
      v.episodes.push_back(kept ? *kept : run_planning_episode(robots, seed, variant, manipulation, config));
      if (progress) progress(variant, k + 1, episodes, v.episodes.back());
    }
    result.variants.push_back(std::move(v));
  }
  return result;
}

}  // namespace pickahead
