// pickahead experiment timing: the wall time of the main computations on this machine, with the shipped
// models on a fresh scene: the simulated camera and physics, M's reward maps and the policy's choice, T's
// prediction, one whole prediction step and one plan. Each is repeated; the table has the median and the
// range. (Google Benchmark, `make bench`, measures the same parts in finer detail: README, "Speed".)

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <memory>
#include <thread>

#include "command.hpp"
#include "options.hpp"
#include "pickahead/agent/learned_policy.hpp"
#include "pickahead/planning/planner.hpp"
#include "pickahead/planning/planning_models.hpp"
#include "pickahead/rewards/reward_maps.hpp"
#include "pickahead/prediction/transition_predictor.hpp"
#include "pickahead/models/torch_runtime.hpp"

namespace pickahead::cli {

namespace {

struct TimingOptions {
  SceneOptions scene;
  ModelOptions models;  // M, T, --samples
  std::string out = "runs/timing";
  int repeats = 5;
  int plan_depth = 4;
  bool json = false;
};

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
Timed time_it(const std::string& name, int repeats, const std::function<void()>& work,
              const std::function<void()>& setup = {}) {
  Timed t{name, {}};
  for (int k = 0; k <= repeats; ++k) {
    if (setup) setup();
    const auto start = std::chrono::steady_clock::now();
    work();
    if (k > 0) t.seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  std::fprintf(stderr, "  %-60s %9.1f ms\n", name.c_str(), t.to_json()["median_ms"].get<double>());
  return t;
}

int timing_command(const TimingOptions& o, const Invocation& invocation) {
  const auto start = std::chrono::steady_clock::now();
  const RobotFactory robots = o.scene.robot_factory();
  const ManipulationModelHandle manipulation = ManipulationModelHandle::load(o.models.manipulation);
  const TransitionModelHandle transition = TransitionModelHandle::load(o.models.transition);
  LearnedPolicyConfig policy_config;
  LearnedPolicy policy(manipulation, policy_config);
  std::unique_ptr<Robot> robot = robots.make(o.scene.seed);
  const OrthographicImage image = robot->take_image(0);
  const Observation measured = Observation::measured(image, 0, robot->bin(0));
  std::mt19937_64 rng(o.scene.seed);
  const std::optional<Choice> first = policy.decide(measured, rng);
  if (!first) throw std::runtime_error("timing: the policy found no action in the scene (seed " + std::to_string(o.scene.seed) + ")");
  const Action action = first->action;
  std::fprintf(stderr, "timing on %s x %d (seed %llu), %d repeats each, %d LibTorch threads:\n", o.scene.objects.c_str(),
               o.scene.count, static_cast<unsigned long long>(o.scene.seed), o.repeats, torch_threads());

  std::vector<Timed> rows;
  rows.push_back(time_it("depth image of a bin, ideal", o.repeats, [&] { (void)robot->ground_truth_image(0); }));
  rows.push_back(time_it("depth image of a bin with the sensor model (take_image)", o.repeats,
                         [&] { (void)robot->take_image(0); }));
  rows.push_back(time_it("scene reset: drop and settle the objects", std::max(1, o.repeats / 2),
                         [&] { (void)robots.make(o.scene.seed + 1); }));
  {
    std::unique_ptr<Robot> acting;
    rows.push_back(time_it("one action of M's choice executed, with the settle after it", o.repeats,
                           [&] { (void)acting->execute(action); }, [&] { acting = robots.make(o.scene.seed); }));
  }
  rows.push_back(time_it("M's reward maps over the whole image (" + std::to_string(policy_config.maps.rotations) +
                             " rotations)", o.repeats,
                         [&] { (void)compute_reward_maps(manipulation, image, policy_config.maps); }));
  // A fresh policy for each timed choice: it keeps the maps of the last state and would only update them.
  std::unique_ptr<LearnedPolicy> fresh;
  const auto new_policy = [&] { fresh = std::make_unique<LearnedPolicy>(manipulation, policy_config); };
  rows.push_back(time_it("the policy's choice on a new measured image (maps of the bin's cells)", o.repeats,
                         [&] { (void)fresh->decide(measured, rng); }, new_policy));
  const int samples = o.models.prediction().samples;  // N
  TransitionPredictor predictor(transition, samples, o.scene.seed);
  Observation state = measured;
  rows.push_back(time_it("T's prediction: N = " + std::to_string(samples) + " samples, sigma_s^2, patch", o.repeats,
                         [&] { predictor.apply(state, action, first->estimated_reward.value_or(1.0)); },
                         [&] { state = measured; }));
  rows.push_back(time_it("one prediction step: T, then the policy's choice by psi - alpha sigma_a", o.repeats,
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
    TransitionPredictor planning_predictor(transition, samples, o.scene.seed, planning_patch_config());
    LearnedProposer proposer(manipulation, policy_config);
    TransitionPlanningModel model(planning_predictor);
    PlannerConfig config;
    config.depth = o.plan_depth;
    config.branching = 3;
    Planner planner(proposer, model, config);
    rows.push_back(time_it("one plan: depth " + std::to_string(o.plan_depth) + ", branching 3, T and M", std::max(1, o.repeats / 2),
                           [&] { (void)planner.plan(measured, rng); }));
  }

  std::printf("| what | median (ms) | range (ms) | repeats |\n|---|---|---|---|\n");
  nlohmann::json table = nlohmann::json::array();
  for (const Timed& t : rows) {
    const nlohmann::json j = t.to_json();
    std::printf("| %s | %.1f | %.1f - %.1f | %d |\n", t.name.c_str(), j["median_ms"].get<double>(), j["min_ms"].get<double>(),
                j["max_ms"].get<double>(), j["repeats"].get<int>());
    table.push_back(j);
  }
  nlohmann::json result = {{"objects", o.scene.objects},
                           {"count", o.scene.count},
                           {"seed", o.scene.seed},
                           {"model", o.models.manipulation},
                           {"transition", o.models.transition},
                           {"torch_threads", torch_threads()},
                           {"rows", table}};
  publish_result(result, "timing", invocation.command_line, start, o.out, o.json);
  return 0;
}

}  // namespace

void add_timing_experiment(CLI::App& experiment, Commands& commands) {
  auto o = std::make_shared<TimingOptions>();
  auto* cmd = experiment.add_subcommand("timing", "wall time of the camera, the physics, M, T, a prediction step and a plan");
  o->scene.add_to(*cmd, "blocks", 40);
  o->scene.seed = 1000;
  ModelOptionSet models;
  models.policy_config = models.alpha = false;
  o->models.add_to(*cmd, models);
  cmd->add_option("--repeats", o->repeats, "timed runs of each part (plans and resets: half)")
      ->check(CLI::Range(1, 1000))->capture_default_str();
  cmd->add_option("--plan-depth", o->plan_depth, "depth of the timed plan")->check(CLI::Range(1, 8))->capture_default_str();
  cmd->add_option("--out", o->out, "folder for result.json")->capture_default_str();
  add_json_flag(*cmd, o->json);
  commands.push_back({cmd, [o](const Invocation& invocation) { return timing_command(*o, invocation); }});
}

}  // namespace pickahead::cli
