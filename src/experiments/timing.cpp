#include "pickahead/experiments/timing.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "pickahead/agent/learned_policy.hpp"
#include "pickahead/models/torch_runtime.hpp"
#include "pickahead/planning/planner.hpp"
#include "pickahead/planning/planning_models.hpp"
#include "pickahead/prediction/transition_predictor.hpp"
#include "pickahead/rewards/reward_maps.hpp"

namespace pickahead {

namespace {

struct Timed {
  std::string name;
  std::vector<double> seconds;
  nlohmann::json to_json() const {
    std::vector<double> s = seconds;
    std::sort(s.begin(), s.end());
    return {{"name", name}, {"repeats", s.size()}, {"median_ms", 1000 * s[s.size() / 2]}, {"min_ms", 1000 * s.front()},
            {"max_ms", 1000 * s.back()}};
  }
};

// Runs `work` once untimed (caches, lazy loading), then `repeats` times timed; `setup` before each run,
// untimed.
Timed time_it(const ExperimentInputs& inputs, const std::string& name, int repeats, const std::function<void()>& work,
              const std::function<void()>& setup = {}) {
  Timed t{name, {}};
  for (int k = 0; k <= repeats; ++k) {
    if (setup) setup();
    const auto start = std::chrono::steady_clock::now();
    work();
    if (k > 0) t.seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  char line[160];
  std::snprintf(line, sizeof line, "  %-60s %9.1f ms", name.c_str(), t.to_json()["median_ms"].get<double>());
  inputs.report(line);
  return t;
}

}  // namespace

const ConfigSchema<TimingSettings>& TimingSettings::schema() {
  using S = TimingSettings;
  static const auto schema = ConfigSchema<S>()
                                 .field("repeats", &S::repeats, 1, 1000, "timed runs of each part (plans and resets: half)")
                                 .field("plan_depth", &S::plan_depth, 1, 8, "depth of the timed plan");
  return schema;
}

nlohmann::json run_timing(const TimingSettings& settings, const ExperimentInputs& inputs) {
  if (inputs.manipulation == nullptr || inputs.transition == nullptr) {
    throw std::invalid_argument("timing: needs M and T");
  }
  const ManipulationModelHandle& manipulation = *inputs.manipulation;
  const TransitionModelHandle& transition = *inputs.transition;
  const RobotFactory& robots = inputs.robots;
  const int repeats = settings.repeats;
  LearnedPolicyConfig policy_config;
  LearnedPolicy policy(manipulation, policy_config);
  std::unique_ptr<Robot> robot = robots.make(inputs.seed);
  const OrthographicImage image = robot->take_image(0);
  const Observation measured = Observation::measured(image, 0, robot->bin(0));
  std::mt19937_64 rng(inputs.seed);
  const std::optional<Choice> first = policy.decide(measured, rng);
  if (!first) throw std::runtime_error("timing: the policy found no action in the scene (seed " + std::to_string(inputs.seed) + ")");
  const Action action = first->action;
  char header[200];
  std::snprintf(header, sizeof header, "timing on %s x %d (seed %llu), %d repeats each, %d LibTorch threads:",
                inputs.objects.c_str(), inputs.count, static_cast<unsigned long long>(inputs.seed), repeats, torch_threads());
  inputs.report(header);

  std::vector<Timed> rows;
  rows.push_back(time_it(inputs, "depth image of a bin, ideal", repeats, [&] { (void)robot->ground_truth_image(0); }));
  rows.push_back(time_it(inputs, "depth image of a bin with the sensor model (take_image)", repeats,
                         [&] { (void)robot->take_image(0); }));
  rows.push_back(time_it(inputs, "scene reset: drop and settle the objects", std::max(1, repeats / 2),
                         [&] { (void)robots.make(inputs.seed + 1); }));
  {
    std::unique_ptr<Robot> acting;
    rows.push_back(time_it(inputs, "one action of M's choice executed, with the settle after it", repeats,
                           [&] { (void)acting->execute(action); }, [&] { acting = robots.make(inputs.seed); }));
  }
  rows.push_back(time_it(inputs, "M's reward maps over the whole image (" + std::to_string(policy_config.maps.rotations) +
                             " rotations)", repeats,
                         [&] { (void)compute_reward_maps(manipulation, image, policy_config.maps); }));
  // A fresh policy for each timed choice: it keeps the maps of the last state and would only update them.
  std::unique_ptr<LearnedPolicy> fresh;
  const auto new_policy = [&] { fresh = std::make_unique<LearnedPolicy>(manipulation, policy_config); };
  rows.push_back(time_it(inputs, "the policy's choice on a new measured image (maps of the bin's cells)", repeats,
                         [&] { (void)fresh->decide(measured, rng); }, new_policy));
  const int samples = inputs.samples;  // N
  TransitionPredictor predictor(transition, samples, inputs.seed);
  Observation state = measured;
  rows.push_back(time_it(inputs, "T's prediction: N = " + std::to_string(samples) + " samples, sigma_s^2, patch", repeats,
                         [&] { predictor.apply(state, action, first->estimated_reward.value_or(1.0)); },
                         [&] { state = measured; }));
  rows.push_back(time_it(inputs, "one prediction step: T, then the policy's choice by psi - alpha sigma_a", repeats,
                         [&] {
                           predictor.apply(state, action, first->estimated_reward.value_or(1.0));
                           (void)fresh->decide(state, rng);
                         },
                         [&] {
                           state = measured;
                           new_policy();
                           (void)fresh->decide(measured, rng);  // the maps of the image the step starts from
                         }));
  {
    TransitionPredictor planning_predictor(transition, samples, inputs.seed, planning_patch_config());
    LearnedProposer proposer(manipulation, policy_config);
    TransitionPlanningModel model(planning_predictor);
    PlannerConfig config;
    config.depth = settings.plan_depth;
    config.branching = 3;
    Planner planner(proposer, model, config);
    rows.push_back(time_it(inputs, "one plan: depth " + std::to_string(settings.plan_depth) + ", branching 3, T and M",
                           std::max(1, repeats / 2), [&] { (void)planner.plan(measured, rng); }));
  }

  nlohmann::json table = nlohmann::json::array();
  for (const Timed& t : rows) table.push_back(t.to_json());
  return {{"objects", inputs.objects},
          {"count", inputs.count},
          {"seed", inputs.seed},
          {"model", inputs.manipulation_path},
          {"transition", inputs.transition_path},
          {"torch_threads", torch_threads()},
          {"rows", table}};
}

ExperimentEntry timing_experiment() {
  ExperimentEntry entry{"timing", "Speed", "Wall time of the main computations on this machine.", "IV-B (picks per hour)",
                        "experiment timing", {"rows", "torch_threads", "seed"}, 8,
                        "--model \"$M/manipulation.pt\" --transition \"$M/transition-bicycle.pt\" $timing --seed 1000 "
                        "--out \"$R/timing\""};
  entry.settings = ExperimentSettings::of(TimingSettings::schema(), {{"repeats", "--repeats"}, {"plan_depth", "--plan-depth"}});
  entry.run = [](const nlohmann::json& settings, const ExperimentInputs& inputs) {
    return run_timing(TimingSettings::schema().from_json(settings, "timing"), inputs);
  };
  return entry;
}

}  // namespace pickahead
