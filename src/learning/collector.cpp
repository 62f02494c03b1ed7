#include "pickahead/learning/collector.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <filesystem>
#include <numbers>
#include <stdexcept>

#include "pickahead/agent/reward_maps.hpp"
#include "pickahead/data/dataset.hpp"
#include "pickahead/robot/gripper.hpp"
#include "pickahead/sim/sim_robot.hpp"

namespace pickahead {

namespace {
constexpr int full_scale_actions = 30000;  // the paper's schedule is defined for this many actions
constexpr int recent_grasps = 200;
}  // namespace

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

nlohmann::json CollectConfig::to_json() const {
  return {{"object_set", object_set},
          {"object_count", object_count},
          {"actions", actions},
          {"random_actions", scaled_random_actions()},
          {"epsilon_zero_at", scaled_epsilon_zero_at()},
          {"retrain_every", retrain_every},
          {"episode_actions", episode_actions},
          {"random_shift_probability", random_shift_probability},
          {"shift_reward_radius_m", shift_reward_radius_m},
          {"seed", seed},
          {"model", model.to_json()},
          {"training", training.to_json()},
          {"sensor_model", sim.camera.sensor_model}};
}

nlohmann::json CollectSummary::to_json() const {
  return {{"actions_before", actions_before}, {"actions_after", actions_after}, {"retrainings", retrainings},
          {"wall_time_s", wall_time_s},       {"grasp_rate", grasp_rate}};
}

double shift_reward(const ManipulationModelHandle& model, const OrthographicImage& before,
                    const OrthographicImage& after, const Action& shift, double radius_m, const RewardMapConfig& maps) {
  auto best_near = [&](const OrthographicImage& image) {
    const RewardMaps m = compute_reward_maps(model, image, maps);
    double best = 0.0;
    for (int r = 0; r < m.geometry.rotations(); ++r) {
      for (int v = 0; v < m.geometry.rows; ++v) {
        for (int u = 0; u < m.geometry.cols; ++u) {
          const Pose p = m.geometry.pose(image, r, v, u);
          if (std::abs(p.x - shift.pose.x) > radius_m || std::abs(p.y - shift.pose.y) > radius_m) continue;
          for (int g = 0; g < grasp_primitive_count; ++g) best = std::max(best, double(m.reward(r, primitive_from_index(g), v, u)));
        }
      }
    }
    return best;
  };
  return std::clamp(best_near(after) - best_near(before), 0.0, 1.0);
}

namespace {

// A uniformly random action in the bin whose fingers clear the walls (the robot refuses the others).
Action random_action(const OrthographicImage& image, const BinGeometry& bin, int bin_index, double shift_probability,
                     std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(-0.5, 0.5);
  std::bernoulli_distribution shift(shift_probability);
  std::uniform_int_distribution<int> grasp(0, grasp_primitive_count - 1), shift_kind(0, 1);
  Action action;
  for (int attempt = 0; attempt < 100; ++attempt) {
    action.bin = bin_index;
    action.primitive = shift(rng) ? primitive_from_index(grasp_primitive_count + shift_kind(rng))
                                  : primitive_from_index(grasp(rng));
    action.pose.x = bin.center_x_m + unit(rng) * bin.inner_size_x_m;
    action.pose.y = bin.center_y_m + unit(rng) * bin.inner_size_y_m;
    // Grasps are symmetric under a half turn, shifts are not.
    action.pose.a = unit(rng) * std::numbers::pi * (is_grasp(action.primitive) ? 1.0 : 2.0);
    action.pose.z = action_height(image, action.pose.x, action.pose.y, action.pose.a, action.primitive);
    if (!fingers_hit_wall(action, bin)) break;
  }
  return action;
}

void save_checkpoint(const ManipulationModelHandle& model, const CollectConfig& config, std::int64_t actions,
                     int retrainings, const TrainingReport& report) {
  ModelMetadata metadata;
  metadata.config = model.config();
  metadata.dataset_id = config.db_path;
  metadata.training_command = "pickahead collect (periodic retraining)";
  metadata.extra = {{"actions_at_training", actions}, {"retrainings", retrainings}, {"training", report.to_json()},
                    {"collection", config.to_json()}};
  // Write then rename: a kill during the write leaves the previous checkpoint intact.
  const std::string temporary = config.model_path + ".tmp";
  model.save(temporary, metadata);
  std::filesystem::rename(temporary, config.model_path);
}

}  // namespace

CollectSummary collect(const CollectConfig& input, const std::function<void(const CollectProgress&)>& on_progress) {
  CollectConfig config = input;
  if (config.db_path.empty()) throw std::invalid_argument("collect: no database path");
  if (config.model_path.empty()) config.model_path = config.db_path + ".model.pt";
  const auto start = std::chrono::steady_clock::now();

  Dataset dataset = Dataset::open(config.db_path, OpenMode::create_or_open);
  const nlohmann::json stored = dataset.collection_config();
  if (stored.is_null() || stored.empty()) {
    dataset.set_collection_config(config.to_json());
  } else if (stored.value("object_set", config.object_set) != config.object_set ||
             stored.value("seed", config.seed) != config.seed) {
    throw std::invalid_argument("collect: " + config.db_path + " was collected with " + stored.dump() +
                                "; resume it with the same --objects and --seed, or use another --db");
  }

  CollectSummary summary;
  summary.actions_before = dataset.action_count();
  ManipulationModelHandle model;
  std::int64_t trained_at = 0;
  int retrainings = 0;
  if (std::filesystem::exists(config.model_path)) {
    model = ManipulationModelHandle::load(config.model_path);
    trained_at = model.metadata().extra.value("actions_at_training", std::int64_t{0});
    retrainings = model.metadata().extra.value("retrainings", 0);
  } else {
    model = ManipulationModelHandle::create(config.model, config.seed);
  }
  TrainingSet training = training_set_from_dataset(dataset, model.config());

  LearnedPolicyConfig greedy = config.policy;
  greedy.selection = ActionSelection::greedy;
  LearnedPolicy policy(model, greedy);
  std::int64_t n = summary.actions_before;
  std::deque<int> recent;
  int run_grasps = 0, run_successes = 0;
  std::uint64_t episode_counter = static_cast<std::uint64_t>(dataset.episodes().size());

  auto report_progress = [&](const std::string& event) {
    if (!on_progress) return;
    CollectProgress p;
    p.actions = n;
    p.target = config.actions;
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    p.actions_per_s = seconds > 0 ? static_cast<double>(n - summary.actions_before) / seconds : 0.0;
    p.eta_s = p.actions_per_s > 0 ? static_cast<double>(config.actions - n) / p.actions_per_s : 0.0;
    int successes = 0;
    for (const int s : recent) successes += s;
    p.recent_grasp_rate = recent.empty() ? 0.0 : static_cast<double>(successes) / static_cast<double>(recent.size());
    p.epsilon = config.epsilon_at(n);
    p.retrainings = retrainings;
    p.event = event;
    on_progress(p);
  };

  while (n < config.actions) {
    // A fresh scene per episode; its seed follows from the run seed and the episode's index, so a
    // resumed run continues deterministically.
    sim::SimConfig sim = config.sim;
    sim.scene.object_set = config.object_set;
    sim.scene.object_count = config.object_count;
    sim.seed = config.seed * 1000003ULL + episode_counter;
    sim::SimRobot robot(sim);
    std::mt19937_64 rng(sim.seed ^ 0x5851f42d4c957f2dULL);
    policy.reset();
    const std::int64_t episode = dataset.begin_episode({config.object_set, config.object_count, sim.seed, "epsilon_greedy"});
    ++episode_counter;
    int bin = 0, step = 0, empty_in_a_row = 0;
    OrthographicImage image = robot.take_image(bin);
    std::int64_t before_id = 0;  // 0: `image` is not stored yet
    while (step < config.episode_actions && n < config.actions) {
      const BinGeometry geometry = robot.bin(bin);
      const double epsilon = config.epsilon_at(n);
      std::uniform_real_distribution<double> unit(0.0, 1.0);
      std::optional<Action> action;
      std::optional<double> estimate;
      std::string used_policy = "random";
      if (bin_looks_empty(image, geometry)) {
        action.reset();
      } else if (unit(rng) < epsilon) {
        action = random_action(image, geometry, bin, config.random_shift_probability, rng);
      } else {
        action = policy.choose(image, geometry, bin, rng);
        if (action) {
          estimate = policy.last_decision()->estimated_reward;
          used_policy = "greedy";
        }
      }
      if (!action) {  // this bin is empty (for the policy): go to the other one
        if (++empty_in_a_row >= robot.bin_count()) break;
        bin = (bin + 1) % robot.bin_count();
        image = robot.take_image(bin);
        before_id = 0;
        continue;
      }
      empty_in_a_row = 0;
      const Outcome outcome = robot.execute(*action);
      if (outcome.refused_collision) continue;  // no robot time, nothing learned: choose again
      const OrthographicImage after = robot.take_image(bin);
      ActionRecord record;
      record.episode_id = episode;
      record.step = step;
      record.action = *action;
      record.outcome = outcome;
      if (is_shift(action->primitive)) {
        record.outcome.reward = shift_reward(model, image, after, *action, config.shift_reward_radius_m, greedy.maps);
      }
      // Random actions too: a failed grasp is not repeated by the greedy one (learned_policy.hpp).
      policy.observe(*action, record.outcome);
      record.estimated_reward = estimate;
      record.cumulative_robot_time_s = robot.robot_time_s();
      record.policy = used_policy;
      record.epsilon = epsilon;
      const RecordedIds ids = before_id != 0 ? dataset.record_action(record, before_id, after)
                                             : dataset.record_action(record, image, after);
      before_id = ids.image_after_id;
      training.append(action_window(image, action->pose, model.config()), action->primitive, record.outcome.reward,
                      grasp_type_label(action->primitive, record.outcome), episode);
      if (is_grasp(action->primitive)) {
        const int success = outcome.reward > 0.5 ? 1 : 0;
        recent.push_back(success);
        if (recent.size() > recent_grasps) recent.pop_front();
        ++run_grasps;
        run_successes += success;
      }
      image = after;
      ++n;
      ++step;
      std::string event;
      if (n - trained_at >= config.retrain_every || n == config.actions) {
        ManipulationTrainingConfig training_config = config.training;
        training_config.seed = config.seed + static_cast<std::uint64_t>(n);
        const TrainingReport report = train_manipulation(model, training, training_config);
        trained_at = n;
        ++retrainings;
        save_checkpoint(model, config, n, retrainings, report);
        char text[160];
        std::snprintf(text, sizeof text, "retrained on %zu windows: validation loss %.3f, accuracy %.1f %% (epoch %d)",
                      training.size(), report.best_validation_loss, 100 * report.best_validation_accuracy,
                      report.best_epoch);
        event = text;
      }
      report_progress(event);
    }
  }
  summary.actions_after = n;
  summary.retrainings = retrainings;
  summary.grasp_rate = run_grasps ? static_cast<double>(run_successes) / run_grasps : 0.0;
  summary.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace pickahead
