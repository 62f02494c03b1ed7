#include "pickahead/learning/collector.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <filesystem>
#include <limits>
#include <optional>
#include <stdexcept>

#include "elapsed_timer.hpp"
#include "exploring_policy.hpp"
#include "retraining.hpp"
#include "pickahead/data/dataset.hpp"
#include "pickahead/learning/published_models.hpp"
#include "pickahead/agent/acting_loop.hpp"

namespace pickahead {

namespace {
constexpr int full_scale_actions = 30000;  // the paper's schedule is defined for this many actions
constexpr int recent_grasps = 200;
constexpr std::uint64_t worker_seed_stride = 1'000'000'000'000ULL;  // episodes per worker, at most
}  // namespace

std::uint64_t CollectConfig::episode_seed(std::uint64_t episode) const {
  const std::uint64_t worker_offset = worker ? static_cast<std::uint64_t>(*worker + 1) * worker_seed_stride : 0;
  return seed * 1000003ULL + worker_offset + episode;
}

int CollectConfig::scaled_random_actions() const {
  if (actions >= full_scale_actions) return random_actions;
  return static_cast<int>(std::lround(random_actions * static_cast<double>(actions) / full_scale_actions));
}

int CollectConfig::scaled_epsilon_zero_at() const {
  if (actions >= full_scale_actions) return epsilon_zero_at;
  return static_cast<int>(std::lround(epsilon_zero_at * static_cast<double>(actions) / full_scale_actions));
}

double CollectConfig::epsilon_at(std::int64_t i) const {
  const int random = scaled_random_actions(), zero = scaled_epsilon_zero_at();
  if (i < random) return 1.0;
  if (i >= zero || zero <= random) return 0.0;
  return 1.0 - static_cast<double>(i - random) / static_cast<double>(zero - random);
}

nlohmann::json CollectSummary::to_json() const {
  return {{"actions_before", actions_before},
          {"actions_after", actions_after},
          {"retrainings", retrainings},
          {"wall_time_s", wall_time_s},
          {"grasp_rate", grasp_rate},
          {"time_s",
           {{"policy", timing.policy_s},
            {"robot", timing.robot_s},
            {"shift_reward", timing.shift_reward_s},
            {"dataset", timing.dataset_s},
            {"retraining", timing.retraining_s}}}};
}

namespace {

using collection::AddElapsed;
using collection::ExploringPolicy;
using collection::Retraining;
using collection::SharedTorchThreads;
using collection::save_checkpoint;

}  // namespace

CollectSummary collect(const RobotFactory& robots, const CollectConfig& config,
                       const std::function<void(const CollectProgress&)>& on_progress) {
  return collect(std::vector<RobotFactory>{robots}, config, on_progress);
}

CollectSummary collect(const std::vector<RobotFactory>& scene_robots, const CollectConfig& input,
                       const std::function<void(const CollectProgress&)>& on_progress) {
  CollectConfig config = input;
  if (scene_robots.size() != config.alternate_scenes.size() + 1) {
    throw std::invalid_argument("collect: " + std::to_string(scene_robots.size()) + " robot factories for " +
                                std::to_string(config.alternate_scenes.size() + 1) + " scenes");
  }
  const RobotFactory& robots = scene_robots.front();
  if (config.db_path.empty()) throw std::invalid_argument("collect: no database path");
  CollectConfig::schema().check_ranges(config, "collect");
  const bool worker = config.worker.has_value();
  const DatasetLocation location = DatasetLocation::parse(config.db_path);
  if (config.model_path.empty() && !worker) {
    if (location.engine != DatasetEngine::sqlite) {
      throw std::invalid_argument("collect: give the checkpoint's path (--model-out) for the dataset " + location.display +
                                  ", or run workers (--worker) beside a trainer (train manipulation --follow)");
    }
    config.model_path = location.target + ".model.pt";
  }
  const auto start = std::chrono::steady_clock::now();

  Dataset dataset = Dataset::open(config.db_path, OpenMode::create_or_open);
  const nlohmann::json stored = dataset.collection_config();
  if (stored.is_null() || stored.empty()) {
    dataset.set_collection_config(config.to_json(robots.description));
  } else if (stored.value("object_set", config.object_set) != config.object_set ||
             stored.value("seed", config.seed) != config.seed ||
             stored.value("alternate_scenes", nlohmann::json::array()) != config.alternate_scenes_json()) {
    throw std::invalid_argument("collect: " + location.display + " was collected with " + stored.dump() +
                                "; resume it with the same --objects, --also-objects and --seed, or use another --db");
  }

  CollectSummary summary;
  summary.actions_before = dataset.action_count();
  const ProgressMeter meter(config.actions, summary.actions_before);  // the rate of this run
  ManipulationModelHandle model;
  std::int64_t trained_at = 0;
  int retrainings = 0;
  std::int64_t acting_model_id = 0;  // worker mode: the published M acted with (0: none yet)
  if (worker) {
    const std::optional<PublishedModel> latest = dataset.latest_model(published_manipulation_model_name);
    model = latest ? load_published_manipulation_model(dataset, *latest)
                   : ManipulationModelHandle::create(config.model, config.seed);
    if (latest) acting_model_id = latest->id;
  } else if (std::filesystem::exists(config.model_path)) {
    model = ManipulationModelHandle::load(config.model_path);
    trained_at = model.metadata().extra.value("actions_at_training", std::int64_t{0});
    retrainings = model.metadata().extra.value("retrainings", 0);
  } else {
    model = ManipulationModelHandle::create(config.model, config.seed);
  }
  // A worker trains nothing, so it needs no windows.
  TrainingSet training = worker ? TrainingSet{} : training_set_from_dataset(dataset, model.config());
  if (!worker && static_cast<std::int64_t>(training.size()) != summary.actions_before) {
    throw std::runtime_error("collect: " + location.display + " holds " + std::to_string(summary.actions_before) +
                             " actions but " + std::to_string(training.size()) + " training windows");
  }
  const TrainingSet extra_training =
      config.also_train_on.empty() || worker ? TrainingSet{} : training_set_from_datasets(config.also_train_on, model.config());
  SharedTorchThreads threads(config.background_training && !worker);
  std::optional<Retraining> retraining;
  const auto start_retraining = [&](std::int64_t actions) {
    retraining.emplace(model, extra_training, training, actions, config.training, config.background_training);
  };
  // Waits for the running retraining, swaps its model in and writes the checkpoint; the event text.
  const auto finish_retraining = [&]() -> std::string {
    Retraining::Result result = retraining->finish();
    retraining.reset();
    model.copy_weights_from(result.model);
    trained_at = result.actions;
    ++retrainings;
    save_checkpoint(model, config, trained_at, retrainings, result.report);
    char text[200];
    const std::string extra = extra_training.size() == 0 ? "" : " + " + std::to_string(extra_training.size()) + " earlier";
    std::snprintf(text, sizeof text, "retrained on %lld%s windows: validation loss %.3f, accuracy %.1f %% (epoch %d)",
                  static_cast<long long>(result.actions), extra.c_str(), result.report.best_validation_loss,
                  100 * result.report.best_validation_accuracy, result.report.best_epoch);
    return text;
  };
  // Resuming: the retraining of the last boundary that a stop lost, on the same windows as before.
  const auto boundary = [&](std::int64_t actions) { return actions / config.retrain_every * config.retrain_every; };
  if (!worker && boundary(summary.actions_before) > trained_at && summary.actions_before < config.actions) {
    start_retraining(boundary(summary.actions_before));
    if (!config.background_training) finish_retraining();
  }

  LearnedPolicyConfig greedy_config = config.policy;
  greedy_config.selection = ActionSelection::greedy;
  LearnedPolicy greedy(model, greedy_config);
  std::int64_t n = summary.actions_before;
  ExploringPolicy policy(greedy, config, n, summary.timing.policy_s);
  std::deque<int> recent;
  int run_grasps = 0, run_successes = 0;
  // This collector's episodes so far: all of the dataset's, or a worker's own (by their seeds).
  std::uint64_t episode_counter = 0;
  const std::uint64_t first_seed = config.episode_seed(0);
  for (const Episode& e : dataset.episodes()) {
    if (!worker || (e.info.seed >= first_seed && e.info.seed - first_seed < worker_seed_stride)) ++episode_counter;
  }
  // Worker mode: swaps in a newer M published by the trainer; the event text, or "" when there is none.
  const auto pick_up_published_model = [&]() -> std::string {
    const std::optional<PublishedModel> latest = dataset.latest_model(published_manipulation_model_name);
    if (!latest || latest->id == acting_model_id) return "";
    model.copy_weights_from(load_published_manipulation_model(dataset, *latest));
    acting_model_id = latest->id;
    ++retrainings;
    return "acting with published M #" + std::to_string(latest->id) + " (trained on " +
           std::to_string(latest->trained_on_actions) + " actions)";
  };

  auto report_progress = [&](const std::string& event) {
    if (!on_progress) return;
    CollectProgress p;
    p.actions = n;
    p.target = config.actions;
    p.progress = meter.read(n);
    int successes = 0;
    for (const int s : recent) successes += s;
    p.recent_grasp_rate = recent.empty() ? 0.0 : static_cast<double>(successes) / static_cast<double>(recent.size());
    p.epsilon = config.epsilon_at(n);
    p.retrainings = retrainings;
    p.event = event;
    on_progress(p);
  };

  // Stores every step with its before and after images, then retrains at the schedule's boundaries.
  class Recorder final : public LoopObserver {
   public:
    explicit Recorder(std::function<void(const Step&)> record) : record_(std::move(record)) {}
    void on_step(const Step& step) override { record_(step); }

   private:
    std::function<void(const Step&)> record_;
  };
  const Robot* robot = nullptr;
  std::int64_t episode = 0;
  std::int64_t before_id = 0;  // the stored image that `before_image_number` is, or 0
  int before_image_number = -1;
  Recorder recorder([&](const Step& step) {
    if (step.after == nullptr) throw std::logic_error("collect: the loop took no image after an action");
    const Action& action = step.choice.action;
    ActionRecord record;
    record.episode_id = episode;
    record.step = step.index;
    record.action = action;
    record.outcome = step.outcome;
    if (is_shift(action.primitive)) {
      const AddElapsed timer(summary.timing.shift_reward_s);
      record.outcome.reward = shift_reward(model, step.before->image, step.after->image, action,
                                           config.shift_reward_radius_m, greedy_config.maps,
                                           config.shift_reward_noise_margin);
    }
    record.estimated_reward = step.choice.estimated_reward;
    record.estimated_sigma = step.choice.estimated_sigma;
    record.cumulative_robot_time_s = robot->robot_time_s();
    record.policy = policy.last_was_random() ? "random" : policy.last_explored_primitive() ? "primitive" : "greedy";
    record.epsilon = policy.epsilon();
    {
      const AddElapsed timer(summary.timing.dataset_s);
      // The before image is stored already when it was the after image of the step before.
      const bool stored_before = before_id != 0 && step.before->image_number == before_image_number;
      const RecordedIds ids = stored_before ? dataset.record_action(record, before_id, step.after->image)
                                            : dataset.record_action(record, step.before->image, step.after->image);
      before_id = ids.image_after_id;
      before_image_number = step.after->image_number;
      if (!worker) training.append(action_window(step.before->image, action.pose, model.config()), action.primitive,
                      record.outcome.reward, grasp_type_label(action.primitive, record.outcome), episode);
    }
    if (is_grasp(action.primitive)) {
      const int success = step.outcome.reward > 0.5 ? 1 : 0;
      recent.push_back(success);
      if (recent.size() > recent_grasps) recent.pop_front();
      ++run_grasps;
      run_successes += success;
    }
    std::string event;
    if (worker) {
      n = dataset.action_count();  // all workers' actions: the schedule is shared
      event = pick_up_published_model();
      report_progress(event);
      return;
    }
    ++n;
    const AddElapsed timer(summary.timing.retraining_s);
    if (n == config.actions) {
      // The last retraining in the foreground, on everything, with all threads.
      if (retraining) event = finish_retraining();
      threads.unshare();
      start_retraining(n);
      event = finish_retraining();
    } else if (n % config.retrain_every == 0) {
      if (retraining) event = finish_retraining();
      start_retraining(n);
      if (!config.background_training) event = finish_retraining();
    }
    report_progress(event);
  });

  LoopSettings settings;
  settings.observe_after_last_action = true;  // every action is stored with its after image
  settings.stop_after_failed_grasps_in_a_row =
      config.episode_failure_limit > 0 ? config.episode_failure_limit : std::numeric_limits<int>::max();
  double loop_s = 0.0;
  while (n < config.actions) {
    // A fresh scene per episode; its seed follows from the run seed and the episode's index, so a
    // resumed run continues deterministically.
    const std::uint64_t seed = config.episode_seed(episode_counter);
    const std::size_t scene_index = config.scene_index(episode_counter);
    std::unique_ptr<Robot> scene;
    {
      const AddElapsed timer(summary.timing.robot_s);
      scene = scene_robots[scene_index].make(seed);
    }
    robot = scene.get();
    std::mt19937_64 rng(seed ^ 0x5851f42d4c957f2dULL);
    const CollectScene kind = config.scene(scene_index);
    episode = dataset.begin_episode({kind.object_set, kind.object_count, seed, "epsilon_greedy"});
    ++episode_counter;
    before_id = 0;
    settings.max_actions = static_cast<int>(std::min<std::int64_t>(config.episode_actions, config.actions - n));
    const AddElapsed timer(loop_s);
    run_acting_loop(*scene, policy, settings, rng, &recorder);
  }
  // The simulation's share is what the loop spent outside the policy, the recording and the retraining.
  const CollectTiming& t = summary.timing;
  summary.timing.robot_s += std::max(0.0, loop_s - t.policy_s - t.shift_reward_s - t.dataset_s - t.retraining_s);
  summary.actions_after = n;
  summary.retrainings = retrainings;
  summary.grasp_rate = run_grasps ? static_cast<double>(run_successes) / run_grasps : 0.0;
  summary.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace pickahead
