// pickahead: the command-line interface. Every experiment command can print its result as one JSON
// object on the last line of stdout (--json).

#include <CLI/CLI.hpp>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>

#include "pickahead/agent/learned_policy.hpp"
#include "pickahead/core/config.hpp"
#include "pickahead/data/dataset.hpp"
#include "pickahead/data/export.hpp"
#include "pickahead/experiments/box_and_blocks.hpp"
#include "pickahead/experiments/grasp_rate.hpp"
#include "pickahead/experiments/learning_curve.hpp"
#include "pickahead/experiments/prediction_sequence.hpp"
#include "pickahead/experiments/transition_eval.hpp"
#include "pickahead/image/colormap.hpp"
#include "pickahead/image/png_io.hpp"
#include "pickahead/learning/collector.hpp"
#include "pickahead/learning/manipulation_training.hpp"
#include "pickahead/learning/transition_training.hpp"
#include "pickahead/models/torch_runtime.hpp"
#include "pickahead/sim/sim_robot.hpp"

namespace {

using namespace pickahead;

// Options shared by the commands that build a simulated scene.
struct SceneOptions {
  std::string objects = "blocks";
  int count = 40;
  std::uint64_t seed = 0;
  std::string config_file;
  bool no_sensor_model = false;

  void add_to(CLI::App& app, const char* default_objects, int default_count) {
    objects = default_objects;
    count = default_count;
    app.add_option("--objects", objects, "object set")
        ->check(CLI::IsMember({"blocks", "mixed", "novel"}))
        ->capture_default_str();
    app.add_option("--count", count, "objects dropped into bin 0")->check(CLI::Range(0, 500))->capture_default_str();
    app.add_option("--seed", seed, "random seed: the same seed gives bit-identical results")->capture_default_str();
    app.add_option("--config", config_file, "JSON file with simulation settings (see docs/config.md)")
        ->check(CLI::ExistingFile);
  }

  sim::SimConfig sim_config(bool sensor_model) const {
    sim::SimConfig config = config_file.empty() ? sim::SimConfig{} : sim::SimConfig::from_json(read_json_file(config_file));
    config.scene.object_set = objects;
    config.scene.object_count = count;
    config.seed = seed;
    config.camera.sensor_model = sensor_model;
    return config;
  }
};

int render(const SceneOptions& scene, const std::string& out, const std::string& color, bool sensor_model) {
  sim::SimRobot robot(scene.sim_config(sensor_model));
  const OrthographicImage image = robot.render_depth(0, sensor_model);
  write_depth_png(out, image);
  std::printf("wrote %s: %d x %d pixels, %.0f px/m, depth %.3f-%.3f m, %d objects in bin 0\n", out.c_str(),
              image.width(), image.height(), image.pixel_density(), image.depth_min_m(), image.depth_max_m(),
              robot.objects_in_bin(0));
  if (!color.empty()) {
    write_rgb_png(color, robot.take_color_image(0));
    std::printf("wrote %s\n", color.c_str());
  }
  return 0;
}

// Baselines by name; "single" and "multiple" are the learned policies on a model file, with settings
// from a LearnedPolicyConfig JSON file when given (its objective is the policy's name).
std::unique_ptr<Policy> make_policy(const std::string& name, const std::string& model_path,
                                    const std::string& policy_config_path) {
  if (name == "single" || name == "multiple") {
    if (model_path.empty()) throw ConfigError("--policy " + name + " needs --model FILE");
    LearnedPolicyConfig config;
    if (!policy_config_path.empty()) {
      const nlohmann::json json = read_json_file(policy_config_path);
      ConfigReader reader(json, policy_config_path);
      config.read(reader);
      reader.reject_unknown_fields();
    }
    config.objective = grasp_objective_from_string(name);
    return std::make_unique<LearnedPolicy>(ManipulationModelHandle::load(model_path), config);
  }
  if (!policy_config_path.empty()) throw ConfigError("--policy-config is for --policy single|multiple, not " + name);
  return make_baseline_policy(name);
}

std::string format_duration(double seconds) {
  char text[32];
  const long s = static_cast<long>(seconds);
  if (s >= 3600) std::snprintf(text, sizeof text, "%ldh%02ldm", s / 3600, (s % 3600) / 60);
  else std::snprintf(text, sizeof text, "%ldm%02lds", s / 60, s % 60);
  return text;
}

// "[#####.....]" for a progress line.
std::string progress_bar(long long done, long long total, int width = 30) {
  const int filled = total > 0 ? static_cast<int>(std::clamp(width * done / total, 0LL, static_cast<long long>(width))) : width;
  return "[" + std::string(static_cast<std::size_t>(filled), '#') + std::string(static_cast<std::size_t>(width - filled), '.') + "]";
}

int run(const SceneOptions& scene, const std::string& policy_name, const std::string& model_path,
        const std::string& policy_config_path, double duration_s, int repeat, bool json) {
  std::vector<EpisodeResult> episodes;
  for (int r = 0; r < repeat; ++r) {
    SceneOptions options = scene;
    options.seed = scene.seed + static_cast<std::uint64_t>(r);
    // Experiments run with the camera's sensor model on (noise, missing pixels at edges).
    sim::SimRobot robot(options.sim_config(!scene.no_sensor_model));
    auto policy = make_policy(policy_name, model_path, policy_config_path);
    std::mt19937_64 rng(options.seed ^ 0x9e3779b97f4a7c15ULL);
    EpisodeLimits limits;
    limits.duration_s = duration_s;
    EpisodeResult result = run_episode(robot, *policy, limits, rng);
    result.objects = options.objects;
    result.count = options.count;
    result.seed = options.seed;
    episodes.push_back(result);
    if (repeat > 1) {
      std::fprintf(stderr, "\r[%d/%d] seed %llu: %d picks, %.1f%% grasp rate", r + 1, repeat,
                   static_cast<unsigned long long>(options.seed), result.picks, 100 * result.grasp_rate());
      if (r + 1 == repeat) std::fprintf(stderr, "\n");
    }
  }
  std::cout << summary_table(episodes);
  if (json) std::cout << summary_json(episodes).dump() << std::endl;
  return 0;
}

int collect_command(CollectConfig config, const SceneOptions& scene, bool json) {
  config.object_set = scene.objects;
  config.object_count = scene.count;
  config.seed = scene.seed;
  config.sim = scene.sim_config(!scene.no_sensor_model);
  std::fprintf(stderr, "collecting into %s: %d actions (%d random, epsilon 0 at %d), retraining every %d (%s)\n",
               config.db_path.c_str(), config.actions, config.scaled_random_actions(), config.scaled_epsilon_zero_at(),
               config.retrain_every, config.background_training ? "beside the collection" : "inline");
  const bool tty = isatty(fileno(stderr));
  const CollectSummary summary = collect(config, [&](const CollectProgress& p) {
    if (!p.event.empty()) std::fprintf(stderr, "%s[%lld] %s\n", tty ? "\r\033[K" : "", static_cast<long long>(p.actions), p.event.c_str());
    if (tty || p.actions % 100 == 0 || p.actions == p.target) {
      std::fprintf(stderr, "%s%s %lld/%lld actions  %.1f actions/s  ETA %s  grasp rate (last 200) %.1f %%  eps %.2f%s",
                   tty ? "\r\033[K" : "", progress_bar(p.actions, p.target).c_str(), static_cast<long long>(p.actions),
                   static_cast<long long>(p.target), p.actions_per_s, format_duration(p.eta_s).c_str(),
                   100 * p.recent_grasp_rate, p.epsilon, tty ? "" : "\n");
    }
  });
  std::fprintf(stderr, "\n");
  std::printf("collected %lld -> %lld actions in %.1f s, %d retrainings, grasp rate of this run %.1f %%\n",
              static_cast<long long>(summary.actions_before), static_cast<long long>(summary.actions_after),
              summary.wall_time_s, summary.retrainings, 100 * summary.grasp_rate);
  const CollectTiming& t = summary.timing;
  std::printf("time: policy %.1f s, robot (simulation) %.1f s, shift rewards %.1f s, dataset %.1f s, retraining %.1f s "
              "(%s)\n",
              t.policy_s, t.robot_s, t.shift_reward_s, t.dataset_s, t.retraining_s,
              config.background_training ? "waiting at the swaps" : "inline");
  if (json) std::cout << summary.to_json().dump() << std::endl;
  return 0;
}

std::string command_line(int argc, char** argv) {
  std::string s;
  for (int i = 0; i < argc; ++i) s += (i ? " " : "") + std::string(argv[i]);
  return s;
}

int train_manipulation_command(const std::string& db, const std::string& out, ManipulationTrainingConfig training,
                               const std::string& init, const std::string& model_config_path,
                               const std::string& teacher_path, const std::string& command, bool json) {
  if (!init.empty() && !model_config_path.empty()) {
    throw ConfigError("train manipulation: --init " + init + " and --model-config " + model_config_path +
                      " both set the architecture; give one");
  }
  const Dataset dataset = Dataset::open(db, OpenMode::read_only);
  const ManipulationModelConfig config = model_config_path.empty()
                                             ? ManipulationModelConfig{}
                                             : ManipulationModelConfig::from_json(read_json_file(model_config_path));
  ManipulationModelHandle model =
      init.empty() ? ManipulationModelHandle::create(config, training.seed) : ManipulationModelHandle::load(init);
  std::fprintf(stderr, "loading training windows from %s ...\n", db.c_str());
  const TrainingSet data = training_set_from_dataset(dataset, model.config());
  std::fprintf(stderr, "%zu windows; training (batch %d, Adam %.0e, at most %d epochs)\n", data.size(),
               training.batch_size, training.learning_rate, training.max_epochs);
  const auto start = std::chrono::steady_clock::now();
  const ManipulationModelHandle teacher =
      teacher_path.empty() ? ManipulationModelHandle{} : ManipulationModelHandle::load(teacher_path);
  if (!teacher.empty()) {
    std::fprintf(stderr, "distilling from %s (weight %.2f)\n", teacher_path.c_str(), training.distillation_weight);
  }
  const TrainingReport report = train_manipulation(model, data, training, [&](const EpochReport& e) {
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::fprintf(stderr, "epoch %3d/%d  train loss %.4f  validation loss %.4f  accuracy %.1f %%  %.1f s  ETA <= %s\n",
                 e.epoch, training.max_epochs, e.train_loss, e.validation_loss, 100 * e.validation_accuracy, e.seconds,
                 format_duration(elapsed / e.epoch * (training.max_epochs - e.epoch)).c_str());
  }, teacher);
  ModelMetadata metadata;
  metadata.config = model.config();
  metadata.dataset_id = db;
  metadata.training_command = command;
  metadata.extra = {{"training", report.to_json()}, {"dataset_actions", dataset.action_count()}};
  if (!teacher.empty()) metadata.extra["teacher"] = teacher_path;
  model.save(out, metadata);
  std::printf("wrote %s: best epoch %d, validation loss %.4f, accuracy %.1f %% (%zu train / %zu validation windows)\n",
              out.c_str(), report.best_epoch, report.best_validation_loss, 100 * report.best_validation_accuracy,
              report.train_samples, report.validation_samples);
  if (json) std::cout << report.to_json().dump() << std::endl;
  return 0;
}

int train_transition_command(const std::string& db, const TransitionTrainingOutput& output,
                             const TransitionModelConfig& model, const TransitionTrainingConfig& training, bool json) {
  const Dataset dataset = Dataset::open(db, OpenMode::read_only);
  const bool tty = isatty(fileno(stderr));
  std::fprintf(stderr, "loading window pairs from %s ...\n", db.c_str());
  const TransitionPairs pairs = transition_pairs_from_dataset(dataset, model, [&](std::size_t done, std::size_t total) {
    if (tty) std::fprintf(stderr, "\r\033[K%s %zu/%zu actions", progress_bar(static_cast<long long>(done), static_cast<long long>(total)).c_str(), done, total);
  });
  std::fprintf(stderr, "%s%zu pairs; training %s (batch %d, %d epochs), checkpoint %s.checkpoint\n", tty ? "\n" : "",
               pairs.size(), to_string(model.architecture).c_str(), training.batch_size, training.epochs,
               output.model_path.c_str());
  TransitionTrainingReport report;
  train_transition(
      pairs, model, training, output, &report,
      [&](const TransitionTrainingProgress& p) {
        if (tty || p.step % 50 == 0 || p.step == p.total_steps) {
          std::fprintf(stderr, "%s%s epoch %d/%d  step %lld/%lld  %.2f steps/s  ETA %s  G %.3f  D %.3f%s", tty ? "\r\033[K" : "",
                       progress_bar(p.step, p.total_steps).c_str(), p.epoch, p.epochs, p.step, p.total_steps, p.steps_per_s,
                       format_duration(p.eta_s).c_str(), p.generator_loss, p.discriminator_loss, tty ? "" : "\n");
        }
      },
      [&](const TransitionEpochReport& e) {
        std::fprintf(stderr, "%sepoch %3d  G %.3f  D %.3f  L1 %.4f  KL %.3f  validation L1 %.2f mm (window) %.2f mm (changed; "
                     "nothing-changes %.2f mm)  %.0f s\n", tty ? "\r\033[K" : "", e.epoch, e.generator_loss,
                     e.discriminator_loss, e.l1, e.kl, e.validation_l1_mm_window, e.validation_l1_mm_changed,
                     e.validation_l1_mm_unchanged_baseline, e.seconds);
      });
  std::printf("wrote %s (%zu train / %zu validation pairs%s)\n", output.model_path.c_str(), report.train_pairs,
              report.validation_pairs, report.resumed ? ", resumed from its checkpoint" : "");
  if (json) std::cout << report.to_json().dump() << std::endl;
  return 0;
}

int eval_transition_command(const std::string& db, const std::vector<std::string>& files, const std::string& out,
                            const TransitionEvalConfig& config, bool json) {
  std::vector<NamedTransitionModel> models;
  for (const std::string& file : files) {
    TransitionModelHandle model = TransitionModelHandle::load(file);
    std::string name = to_string(model.config().architecture);
    for (const auto& m : models) {
      if (m.name == name) name = std::filesystem::path(file).stem().string();
    }
    models.push_back({name, model});
  }
  const Dataset dataset = Dataset::open(db, OpenMode::read_only);
  std::fprintf(stderr, "loading window pairs from %s ...\n", db.c_str());
  const TransitionPairs held_out = held_out_pairs(transition_pairs_from_dataset(dataset, models.front().model.config()), models);
  std::fprintf(stderr, "%zu held-out pairs (the validation episodes of the training runs); predicting with N = %d ...\n",
               held_out.size(), config.samples);
  const TransitionEvalResult result = evaluate_transition_models(held_out, models, config);
  std::printf("%zu held-out pairs from %s; errors in mm, calibration of sigma (+1 mm floor), NLL in nats (mm)\n",
              result.pairs, db.c_str());
  std::printf("%-16s %9s %9s %9s %9s %7s %7s %9s %7s %9s\n", "predictor", "L1 chg", "RMSE chg", "L1 win", "RMSE win",
              "<=1sig", "<=2sig", "Spearman", "NLL", "ms/pred");
  for (std::size_t k = 0; k < result.names.size(); ++k) {
    const TransitionMetrics& m = result.reports[k].all;
    const std::string spearman = m.spearman_sigma_error ? std::to_string(*m.spearman_sigma_error).substr(0, 6) : "-";
    std::printf("%-16s %9.2f %9.2f %9.2f %9.2f %7.3f %7.3f %9s %7.2f %9.2f\n", result.names[k].c_str(), m.l1_mm_changed,
                m.rmse_mm_changed, m.l1_mm_window, m.rmse_mm_window, m.within_1sigma, m.within_2sigma, spearman.c_str(),
                m.nll_mm, result.ms_per_prediction[k]);
  }
  if (!out.empty()) {
    std::filesystem::create_directories(out);
    const std::string grid = (std::filesystem::path(out) / "transition-grid.png").string();
    write_rgb_png(grid, result.grid.image);
    std::ofstream(std::filesystem::path(out) / "transition-eval.json") << result.to_json().dump(2) << "\n";
    std::string labels;
    for (const auto& l : result.grid.column_labels) labels += (labels.empty() ? "" : " | ") + l;
    std::printf("wrote %s (columns: %s; sigma blue 0 to red %.1f mm) and transition-eval.json\n", grid.c_str(),
                labels.c_str(), 1000 * result.grid_sigma_max_m);
  }
  if (json) std::cout << result.to_json().dump() << std::endl;
  return 0;
}

int predict_command(const SceneOptions& scene, const std::string& manipulation_path, const std::string& transition_path,
                    PredictionSequenceConfig config, const std::string& out, bool json) {
  sim::SimRobot robot(scene.sim_config(!scene.no_sensor_model));
  config.seed = scene.seed;
  const PredictionSequence sequence = predict_sequence(robot, ManipulationModelHandle::load(manipulation_path),
                                                       TransitionModelHandle::load(transition_path), config);
  std::printf("%4s %-10s %9s %8s %7s %10s %12s %14s\n", "step", "primitive", "estimate", "sigma_a", "reward", "max sigma",
              "L1 predicted", "L1 first image");
  for (std::size_t t = 0; t < sequence.steps.size(); ++t) {
    const PredictionStep& s = sequence.steps[t];
    std::printf("%4zu %-10s %9.3f %8.4f %7.0f %7.1f mm %9.2f mm %11.2f mm\n", t + 1,
                std::string(to_string(s.action.primitive)).c_str(), s.estimated_reward, s.sigma_a, s.true_reward,
                1000 * s.max_sigma_m, s.l1_mm, s.l1_mm_nothing_changes);
  }
  if (!out.empty()) {
    write_rgb_png(out, sequence.picture());
    std::printf("wrote %s (rows: steps; columns: true image | predicted image | |error| 0-20 mm | sigma)\n", out.c_str());
  }
  if (json) std::cout << sequence.to_json().dump() << std::endl;
  return 0;
}

int dataset_info_command(const std::string& db, bool json) {
  const Dataset dataset = Dataset::open(db, OpenMode::read_only);
  const DatasetStats stats = dataset.stats();
  std::printf("%s: %lld episodes, %lld actions, %lld images, %.1f MB on disk\n", db.c_str(),
              static_cast<long long>(stats.episodes), static_cast<long long>(stats.actions),
              static_cast<long long>(stats.images), stats.size_on_disk_bytes() / 1e6);
  std::printf("%-10s %9s %8s %12s\n", "primitive", "attempts", "refused", "mean reward");
  nlohmann::json per = nlohmann::json::object();
  for (int i = 0; i < primitive_count; ++i) {
    const auto& p = stats.per_primitive[static_cast<std::size_t>(i)];
    const std::string name(to_string(primitive_from_index(i)));
    std::printf("%-10s %9lld %8lld %12.3f\n", name.c_str(), static_cast<long long>(p.attempts),
                static_cast<long long>(p.refused), p.mean_reward);
    per[name] = {{"attempts", p.attempts}, {"refused", p.refused}, {"mean_reward", p.mean_reward}};
  }
  if (json) {
    std::cout << nlohmann::json{{"episodes", stats.episodes}, {"actions", stats.actions}, {"images", stats.images},
                                {"size_on_disk_bytes", stats.size_on_disk_bytes()}, {"per_primitive", per}}
                     .dump()
              << std::endl;
  }
  return 0;
}

// Failed grasps of the grasp-rate experiment as pictures (one each and a grid) and a JSON list.
class FailureLog {
 public:
  explicit FailureLog(std::string dir) : dir_(std::move(dir)) {
    if (!dir_.empty()) std::filesystem::create_directories(dir_);
  }
  void add(const GraspAttempt& attempt) {
    if (dir_.empty() || attempt.outcome.reward > 0.5) return;
    const std::string name = "failure-" + std::to_string(attempt.episode_seed) + "-" +
                             std::to_string(attempt.action_index) + ".png";
    RgbImage picture = grasp_picture(*attempt.image, attempt.action);
    write_rgb_png((std::filesystem::path(dir_) / name).string(), picture);
    pictures_.push_back(std::move(picture));
    const Pose& p = attempt.action.pose;
    list_.push_back({{"picture", name},
                     {"seed", attempt.episode_seed},
                     {"action_index", attempt.action_index},
                     {"primitive", std::string(to_string(attempt.action.primitive))},
                     {"x_m", p.x}, {"y_m", p.y}, {"z_m", p.z}, {"a_rad", p.a},
                     {"estimated_reward", attempt.estimated_reward ? nlohmann::json(*attempt.estimated_reward) : nlohmann::json()},
                     {"final_opening_m", attempt.outcome.final_opening_m},
                     {"objects_lost", attempt.outcome.objects_lost},
                     {"physics_reset", attempt.outcome.physics_reset}});
  }
  // Writes failures.json and failures.png (rows of `per_row`); returns how many failures there were.
  std::size_t finish(int per_row = 8) const {
    if (dir_.empty()) return 0;
    std::ofstream(std::filesystem::path(dir_) / "failures.json") << list_.dump(1) << "\n";
    if (pictures_.empty()) return 0;
    std::vector<RgbImage> rows;
    for (std::size_t i = 0; i < pictures_.size(); i += static_cast<std::size_t>(per_row)) {
      std::vector<RgbImage> row(pictures_.begin() + static_cast<std::ptrdiff_t>(i),
                                pictures_.begin() + static_cast<std::ptrdiff_t>(std::min(pictures_.size(), i + per_row)));
      while (row.size() < static_cast<std::size_t>(per_row)) {  // white fill keeps the rows equally wide
        row.push_back({row.front().width, row.front().height,
                       std::vector<std::uint8_t>(row.front().rgb.size(), 255)});
      }
      rows.push_back(hconcat(row));
    }
    write_rgb_png((std::filesystem::path(dir_) / "failures.png").string(), vconcat(rows));
    return pictures_.size();
  }

 private:
  std::string dir_;
  std::vector<RgbImage> pictures_;
  nlohmann::json list_ = nlohmann::json::array();
};

int eval_grasp_rate_command(const SceneOptions& scene, const std::string& policy_name, const std::string& model_path,
                            const std::string& policy_config_path, GraspRateConfig config,
                            const std::string& failures_dir, bool json) {
  config.sim = scene.sim_config(!scene.no_sensor_model);
  config.seed = scene.seed;
  auto policy = make_policy(policy_name, model_path, policy_config_path);
  FailureLog failures(failures_dir);
  config.on_grasp = [&](const GraspAttempt& attempt) { failures.add(attempt); };
  const GraspRateResult result = run_grasp_rate(*policy, config);
  if (!failures_dir.empty()) {
    std::fprintf(stderr, "%zu failed grasps: %s/failures.png and failures.json\n", failures.finish(), failures_dir.c_str());
  }
  const nlohmann::json j = result.to_json();
  std::printf("%s on %s (%d objects, %d grasps without replacement, %d episodes from seed %llu): grasp rate %.1f %% "
              "(%d / %d), per episode %.1f +- %.1f %%\n",
              result.policy.c_str(), scene.objects.c_str(), scene.count, config.grasps, config.episodes,
              static_cast<unsigned long long>(config.seed), 100 * result.grasp_rate(), result.successes(),
              result.attempts(), 100 * j["grasp_rate_episode_mean"].get<double>(), 100 * j["grasp_rate_stderr"].get<double>());
  if (json) {
    nlohmann::json out = j;
    out["objects"] = scene.objects;
    out["count"] = scene.count;
    out["model"] = model_path;
    std::cout << out.dump() << std::endl;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"pickahead: uncertainty-aware robotic bin picking in simulation"};
  app.require_subcommand(1);

  SceneOptions render_scene;
  std::string render_out, render_color;
  bool render_sensor = false;
  auto* render_cmd = app.add_subcommand("render", "write the 16-bit depth image of bin 0 of a freshly dropped scene");
  render_scene.add_to(*render_cmd, "blocks", 40);
  render_cmd->add_option("--out", render_out, "16-bit depth PNG to write")->required();
  render_cmd->add_option("--color", render_color, "also write a colour picture (8-bit RGB PNG)");
  render_cmd->add_flag("--sensor-model", render_sensor, "apply the stereo sensor model (noise, missing edges)");

  SceneOptions run_scene;
  std::string policy = "heuristic";
  double duration_s = 120.0;
  int repeat = 1;
  bool json = false;
  auto* run_cmd = app.add_subcommand("run", "Box and Blocks loop: image, action, ... for a fixed robot time");
  run_scene.add_to(*run_cmd, "blocks", 40);
  std::string run_model;
  run_cmd->add_option("--policy", policy, "policy")
      ->check(CLI::IsMember({"random", "heuristic", "single", "multiple"}))
      ->capture_default_str();
  run_cmd->add_option("--model", run_model, "manipulation model for --policy single|multiple")->check(CLI::ExistingFile);
  std::string run_policy_config;
  run_cmd->add_option("--policy-config", run_policy_config, "JSON file with learned-policy settings (docs/config.md)")
      ->check(CLI::ExistingFile);
  run_cmd->add_option("--duration", duration_s, "robot time in seconds")->check(CLI::Range(1.0, 1e7))->capture_default_str();
  run_cmd->add_option("--repeat", repeat, "episodes with seeds seed, seed+1, ...; prints mean +- standard error")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  run_cmd->add_flag("--no-sensor-model", run_scene.no_sensor_model, "ideal depth images (no noise, no missing pixels)");
  run_cmd->add_flag("--json", json, "print the result as one JSON object on the last line");

  // collect
  SceneOptions collect_scene;
  CollectConfig collect_config;
  bool collect_json = false;
  collect_config.training.max_epochs = 8;  // periodic retraining warm-starts: fewer epochs suffice
  auto* collect_cmd = app.add_subcommand("collect", "self-supervised data collection with periodic retraining of M");
  collect_scene.add_to(*collect_cmd, "mixed", 25);
  collect_cmd->add_option("--actions", collect_config.actions, "actions in the dataset when done")
      ->check(CLI::Range(1, 10000000))->capture_default_str();
  collect_cmd->add_option("--db", collect_config.db_path, "SQLite dataset (created, or resumed)")->required();
  collect_cmd->add_option("--model-out", collect_config.model_path, "checkpoint of M (default: DB.model.pt)");
  collect_cmd->add_option("--retrain-every", collect_config.retrain_every, "actions between retrainings")
      ->check(CLI::Range(1, 10000000))->capture_default_str();
  collect_cmd->add_option("--random-actions", collect_config.random_actions, "random actions first (at 30000 actions; scaled)")
      ->check(CLI::Range(0, 10000000))->capture_default_str();
  collect_cmd->add_option("--epsilon-zero-at", collect_config.epsilon_zero_at, "epsilon reaches 0 here (at 30000 actions; scaled)")
      ->check(CLI::Range(0, 10000000))->capture_default_str();
  collect_cmd->add_option("--episode-actions", collect_config.episode_actions, "actions per scene")
      ->check(CLI::Range(1, 10000000))->capture_default_str();
  collect_cmd->add_option("--epochs", collect_config.training.max_epochs, "at most this many epochs per retraining")
      ->check(CLI::Range(1, 100000))->capture_default_str();
  collect_cmd->add_option("--lr", collect_config.training.learning_rate, "Adam learning rate of the retraining")
      ->check(CLI::Range(1e-7, 1.0))->capture_default_str();
  collect_cmd->add_option("--steps-per-epoch", collect_config.training.max_steps_per_epoch, "cap per epoch (0: full pass)")
      ->check(CLI::Range(0, 100000000))->capture_default_str();
  bool inline_training = false;
  collect_cmd->add_flag("--inline-training", inline_training,
                        "retrain between actions (the robot waits) instead of beside the collection, one interval behind");
  std::string collect_model_config;
  collect_cmd->add_option("--model-config", collect_model_config, "JSON file with the architecture of M (widths)")
      ->check(CLI::ExistingFile);
  collect_cmd->add_option("--rotations", collect_config.policy.maps.rotations, "rotations of the reward maps")
      ->check(CLI::Range(1, 64))->capture_default_str();
  collect_cmd->add_flag("--no-sensor-model", collect_scene.no_sensor_model, "ideal depth images");
  collect_cmd->add_flag("--json", collect_json, "print the summary as one JSON object on the last line");

  // train manipulation
  auto* train_cmd = app.add_subcommand("train", "train a model on a dataset");
  train_cmd->require_subcommand(1);
  auto* train_m = train_cmd->add_subcommand("manipulation", "train the manipulation model M");
  std::string train_db, train_out, train_init;
  ManipulationTrainingConfig train_config;
  bool train_json = false;
  train_m->add_option("--db", train_db, "SQLite dataset")->required()->check(CLI::ExistingFile);
  train_m->add_option("--out", train_out, "model file to write")->required();
  train_m->add_option("--init", train_init, "start from this model (warm start)")->check(CLI::ExistingFile);
  std::string train_model_config, train_teacher;
  train_m->add_option("--teacher", train_teacher, "distil from this model (soft targets on all outputs)")
      ->check(CLI::ExistingFile);
  train_m->add_option("--distillation-weight", train_config.distillation_weight,
                      "share of the loss on the teacher's outputs (with --teacher)")
      ->check(CLI::Range(0.0, 1.0))->capture_default_str();
  train_m->add_option("--model-config", train_model_config, "JSON file with the architecture of M (widths), without --init")
      ->check(CLI::ExistingFile);
  train_m->add_option("--epochs", train_config.max_epochs, "at most this many epochs")->check(CLI::Range(1, 100000))->capture_default_str();
  train_m->add_option("--patience", train_config.patience, "early stopping patience")->check(CLI::Range(1, 100000))->capture_default_str();
  train_m->add_option("--batch", train_config.batch_size, "batch size")->check(CLI::Range(2, 4096))->capture_default_str();
  train_m->add_option("--lr", train_config.learning_rate, "Adam learning rate")->check(CLI::Range(1e-7, 1.0))->capture_default_str();
  train_m->add_option("--seed", train_config.seed, "seed")->capture_default_str();
  train_m->add_flag("--json", train_json, "print the training report as one JSON object on the last line");

  // train transition
  auto* train_t = train_cmd->add_subcommand("transition", "train the transition model T (BicycleGAN, Pix2Pix or VAE)");
  std::string transition_db, transition_architecture = "bicycle", transition_model_config, transition_training_config;
  TransitionTrainingOutput transition_output;
  TransitionTrainingConfig transition_training;
  bool transition_json = false;
  train_t->add_option("--model", transition_architecture, "architecture")
      ->check(CLI::IsMember({"bicycle", "pix2pix", "vae"}))->capture_default_str();
  train_t->add_option("--db", transition_db, "SQLite dataset")->required()->check(CLI::ExistingFile);
  train_t->add_option("--out", transition_output.model_path, "model file to write (resumes OUT.checkpoint if present)")->required();
  train_t->add_option("--grids", transition_output.grid_directory, "folder for a picture grid per epoch (default: OUT-grids)");
  train_t->add_option("--model-config", transition_model_config, "JSON file with the network's widths (see docs/config.md)")
      ->check(CLI::ExistingFile);
  train_t->add_option("--training-config", transition_training_config, "JSON file with training settings")
      ->check(CLI::ExistingFile);
  train_t->add_option("--epochs", transition_training.epochs, "epochs")->check(CLI::Range(1, 1000000))->capture_default_str();
  train_t->add_option("--steps-per-epoch", transition_training.max_steps_per_epoch, "cap per epoch (0: full pass)")
      ->check(CLI::Range(0, 100000000))->capture_default_str();
  train_t->add_option("--batch", transition_training.batch_size, "batch size")->check(CLI::Range(2, 4096))->capture_default_str();
  train_t->add_option("--seed", transition_training.seed, "seed")->capture_default_str();
  train_t->add_flag("--json", transition_json, "print the training report as one JSON object on the last line");

  // dataset info / export
  auto* dataset_cmd = app.add_subcommand("dataset", "inspect or export a dataset");
  dataset_cmd->require_subcommand(1);
  std::string info_db, export_db, export_out;
  bool info_json = false;
  auto* info_cmd = dataset_cmd->add_subcommand("info", "counts, reward rate per primitive, size on disk");
  info_cmd->add_option("db", info_db, "SQLite dataset")->required()->check(CLI::ExistingFile);
  info_cmd->add_flag("--json", info_json, "print one JSON object on the last line");
  std::string curve_db, curve_out;
  int curve_block = 500;
  bool curve_json = false;
  auto* curve_cmd = dataset_cmd->add_subcommand("curve", "learning curve of a collection: grasp rate per block (SVG)");
  curve_cmd->add_option("db", curve_db, "SQLite dataset")->required()->check(CLI::ExistingFile);
  curve_cmd->add_option("--out", curve_out, "SVG file to write");
  curve_cmd->add_option("--block", curve_block, "actions per point")->check(CLI::Range(1, 10000000))->capture_default_str();
  curve_cmd->add_flag("--json", curve_json, "print the points as one JSON object on the last line");
  auto* export_cmd = dataset_cmd->add_subcommand("export", "images as 16-bit PNG and an index.csv");
  export_cmd->add_option("db", export_db, "SQLite dataset")->required()->check(CLI::ExistingFile);
  export_cmd->add_option("--out", export_out, "output folder")->required();

  // eval grasp-rate
  auto* eval_cmd = app.add_subcommand("eval", "evaluate a policy");
  eval_cmd->require_subcommand(1);
  auto* eval_gr = eval_cmd->add_subcommand("grasp-rate", "grasp N objects out of the bin without replacement");
  SceneOptions eval_scene;
  eval_scene.add_to(*eval_gr, "mixed", 25);
  std::string eval_policy = "single", eval_model;
  GraspRateConfig eval_config;
  bool eval_json = false;
  eval_gr->add_option("--policy", eval_policy, "policy")
      ->check(CLI::IsMember({"random", "heuristic", "single", "multiple"}))->capture_default_str();
  eval_gr->add_option("--model", eval_model, "manipulation model")->check(CLI::ExistingFile);
  std::string eval_policy_config;
  eval_gr->add_option("--policy-config", eval_policy_config, "JSON file with learned-policy settings (docs/config.md)")
      ->check(CLI::ExistingFile);
  eval_gr->add_option("--grasps", eval_config.grasps, "objects to take out per episode")->check(CLI::Range(1, 500))->capture_default_str();
  eval_gr->add_option("--episodes", eval_config.episodes, "episodes (seeds seed, seed+1, ...)")->check(CLI::Range(1, 100000))->capture_default_str();
  eval_gr->add_flag("--no-sensor-model", eval_scene.no_sensor_model, "ideal depth images");
  std::string eval_failures;
  eval_gr->add_option("--failures", eval_failures, "write a picture of every failed grasp, a grid and a JSON list here");
  eval_gr->add_flag("--json", eval_json, "print one JSON object on the last line");

  auto* eval_t = eval_cmd->add_subcommand("transition", "transition models vs baselines on held-out pairs");
  std::string eval_t_db, eval_t_out;
  std::vector<std::string> eval_t_models;
  TransitionEvalConfig eval_t_config;
  bool eval_t_json = false;
  eval_t->add_option("--db", eval_t_db, "SQLite dataset the models were trained on")->required()->check(CLI::ExistingFile);
  eval_t->add_option("--models", eval_t_models, "transition model files")->required()->check(CLI::ExistingFile);
  eval_t->add_option("--out", eval_t_out, "folder for the picture grid and the metrics JSON");
  eval_t->add_option("--pairs", eval_t_config.max_pairs, "at most this many held-out pairs (0: all)")
      ->check(CLI::Range(0, 100000000))->capture_default_str();
  eval_t->add_option("--samples", eval_t_config.samples, "N latent samples per prediction")->check(CLI::Range(2, 1000))->capture_default_str();
  eval_t->add_option("--grid-rows", eval_t_config.grid_examples, "examples in the picture grid")->check(CLI::Range(0, 64))->capture_default_str();
  eval_t->add_option("--seed", eval_t_config.seed, "seed of the latent samples")->capture_default_str();
  eval_t->add_flag("--json", eval_t_json, "print one JSON object on the last line");

  // predict
  auto* predict_cmd = app.add_subcommand("predict", "several actions ahead from one image: predicted vs true images");
  SceneOptions predict_scene;
  predict_scene.add_to(*predict_cmd, "mixed", 25);
  std::string predict_manipulation = "models/manipulation.pt", predict_transition = "models/transition-bicycle.pt", predict_out;
  PredictionSequenceConfig predict_config;
  predict_config.policy.shifts = false;
  bool predict_json = false;
  predict_cmd->add_option("--model", predict_manipulation, "manipulation model M")->check(CLI::ExistingFile)->capture_default_str();
  predict_cmd->add_option("--transition", predict_transition, "transition model T")->check(CLI::ExistingFile)->capture_default_str();
  predict_cmd->add_option("--steps", predict_config.steps, "actions after the one image")->check(CLI::Range(1, 100))->capture_default_str();
  predict_cmd->add_option("--samples", predict_config.samples, "N latent samples")->check(CLI::Range(2, 1000))->capture_default_str();
  predict_cmd->add_option("--out", predict_out, "PNG picture of the sequence");
  predict_cmd->add_flag("--no-sensor-model", predict_scene.no_sensor_model, "ideal depth images");
  predict_cmd->add_flag("--json", predict_json, "print one JSON object on the last line");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);  // prints the message, which names the argument
    return 2;
  }
  try {
    if (render_cmd->parsed()) return render(render_scene, render_out, render_color, render_sensor);
    if (run_cmd->parsed()) return run(run_scene, policy, run_model, run_policy_config, duration_s, repeat, json);
    if (collect_cmd->parsed()) {
      if (!collect_model_config.empty()) {
        collect_config.model = ManipulationModelConfig::from_json(read_json_file(collect_model_config));
      }
      collect_config.background_training = !inline_training;
      return collect_command(collect_config, collect_scene, collect_json);
    }
    if (train_m->parsed()) {
      return train_manipulation_command(train_db, train_out, train_config, train_init, train_model_config,
                                        train_teacher, command_line(argc, argv), train_json);
    }
    if (train_t->parsed()) {
      const auto architecture = transition_architecture_from_string(transition_architecture);
      TransitionModelConfig model = TransitionModelConfig::defaults(architecture);
      if (!transition_model_config.empty()) {
        nlohmann::json json = read_json_file(transition_model_config);
        if (json.is_object() && !json.contains("architecture")) json["architecture"] = transition_architecture;
        model = TransitionModelConfig::from_json(json);
        if (model.architecture != architecture) {
          throw ConfigError(transition_model_config + ": architecture " + to_string(model.architecture) +
                            " but --model " + transition_architecture);
        }
      }
      if (!transition_training_config.empty()) {
        // The file gives the defaults; options given on the command line win.
        TransitionTrainingConfig from_file;
        const nlohmann::json json = read_json_file(transition_training_config);
        ConfigReader reader(json, "transition_training");
        from_file.read(reader);
        reader.reject_unknown_fields();
        if (train_t->count("--epochs")) from_file.epochs = transition_training.epochs;
        if (train_t->count("--steps-per-epoch")) from_file.max_steps_per_epoch = transition_training.max_steps_per_epoch;
        if (train_t->count("--batch")) from_file.batch_size = transition_training.batch_size;
        if (train_t->count("--seed")) from_file.seed = transition_training.seed;
        transition_training = from_file;
      }
      if (transition_output.grid_directory.empty()) transition_output.grid_directory = transition_output.model_path + "-grids";
      transition_output.provenance.dataset_id = transition_db;
      transition_output.provenance.training_command = command_line(argc, argv);
      return train_transition_command(transition_db, transition_output, model, transition_training, transition_json);
    }
    if (info_cmd->parsed()) return dataset_info_command(info_db, info_json);
    if (curve_cmd->parsed()) {
      const auto curve = learning_curve(Dataset::open(curve_db, OpenMode::read_only), curve_block);
      std::printf("%9s %7s %10s %13s %17s %8s\n", "actions", "grasps", "grasp rate", "greedy grasps", "greedy grasp rate",
                  "epsilon");
      for (const auto& p : curve) {
        std::printf("%9lld %7d %9.1f%% %13d %16.1f%% %8.2f\n", static_cast<long long>(p.actions_end), p.grasps,
                    p.grasps ? 100.0 * p.successes / p.grasps : 0.0, p.greedy_grasps,
                    p.greedy_grasps ? 100.0 * p.greedy_successes / p.greedy_grasps : 0.0, p.mean_epsilon);
      }
      if (!curve_out.empty()) {
        std::ofstream(curve_out) << learning_curve_svg(curve, "Self-supervised collection: " + curve_db);
        std::printf("wrote %s\n", curve_out.c_str());
      }
      if (curve_json) std::cout << nlohmann::json{{"points", learning_curve_json(curve)}}.dump() << std::endl;
      return 0;
    }
    if (export_cmd->parsed()) {
      const auto summary = export_dataset(Dataset::open(export_db, OpenMode::read_only), export_out);
      std::printf("exported %lld actions and %lld images to %s\n", static_cast<long long>(summary.actions),
                  static_cast<long long>(summary.images), export_out.c_str());
      return 0;
    }
    if (predict_cmd->parsed()) {
      return predict_command(predict_scene, predict_manipulation, predict_transition, predict_config, predict_out, predict_json);
    }
    if (eval_t->parsed()) return eval_transition_command(eval_t_db, eval_t_models, eval_t_out, eval_t_config, eval_t_json);
    if (eval_gr->parsed()) return eval_grasp_rate_command(eval_scene, eval_policy, eval_model, eval_policy_config, eval_config,
                                                           eval_failures, eval_json);
  } catch (const ConfigError& e) {
    std::cerr << "pickahead: configuration error: " << e.what() << std::endl;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "pickahead: error: " << e.what() << std::endl;
    return 1;
  }
  return 0;
}
