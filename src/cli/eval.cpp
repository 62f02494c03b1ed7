// pickahead eval grasp-rate | transition: a policy's grasp rate, and transition models on held-out pairs.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iostream>
#include <memory>

#include "command.hpp"
#include "options.hpp"
#include "pickahead/core/progress.hpp"
#include "pickahead/experiments/failure_log.hpp"
#include "pickahead/experiments/grasp_rate.hpp"
#include "pickahead/experiments/transition_eval.hpp"
#include "pickahead/experiments/type_calibration.hpp"
#include "pickahead/image/png_io.hpp"
#include "pickahead/learning/transition_pairs.hpp"
#include "pickahead/core/atomic_file.hpp"

namespace pickahead::cli {

namespace {

struct GraspRateOptions {
  SceneOptions scene;
  PolicyOptions policy;
  GraspRateConfig config;
  std::string failures;
  bool json = false;
};

int eval_grasp_rate(const GraspRateOptions& o) {
  GraspRateConfig config = o.config;
  config.seed = o.scene.seed;
  const auto policy = make_policy(o.policy.name, o.policy.spec());
  GraspFailureLog failures(o.failures);
  config.on_grasp = [&](const GraspAttempt& attempt) { failures.add(attempt); };
  const GraspRateResult result = run_grasp_rate(o.scene.robot_factory(), *policy, config);
  if (!o.failures.empty()) {
    std::fprintf(stderr, "%zu failed grasps: %s/failures.png and failures.json\n", failures.finish(), o.failures.c_str());
  }
  const nlohmann::json j = result.to_json();
  std::printf("%s on %s (%d objects, %d grasps without replacement, %d episodes from seed %llu): grasp rate %.1f %% "
              "(%d / %d), per episode %.1f +- %.1f %%\n",
              result.policy.c_str(), o.scene.objects.c_str(), o.scene.count, config.grasps, config.episodes,
              static_cast<unsigned long long>(config.seed), 100 * result.grasp_rate(), result.successes(),
              result.attempts(), 100 * j["grasp_rate_episode_mean"].get<double>(), 100 * j["grasp_rate_stderr"].get<double>());
  if (o.json) {
    nlohmann::json out = j;
    out["objects"] = o.scene.objects;
    out["count"] = o.scene.count;
    out["model"] = o.policy.models.manipulation;
    std::cout << out.dump() << std::endl;
  }
  return 0;
}

struct TypeCalibrationOptions {
  std::string db, model;
  int bins = 10;
  bool json = false;
};

int eval_type_calibration(const TypeCalibrationOptions& o) {
  const ManipulationModelHandle model = ManipulationModelHandle::load(o.model);
  const Dataset dataset = Dataset::open(o.db, OpenMode::read_only);
  const TypeCalibration c = type_calibration(training_set_from_dataset(dataset, model.config()), model, o.bins);
  std::printf("type head of %s on the successful grasps of %s (%d): predicted share of two or more %.3f, actual %.3f, "
              "Brier score %.4f, expected calibration error %.3f\n",
              o.model.c_str(), o.db.c_str(), c.successful_grasps, c.mean_predicted, c.actual_share, c.brier_score,
              c.expected_calibration_error);
  std::printf("%-12s %8s %14s %12s\n", "predicted q", "grasps", "mean predicted", "actual share");
  for (const auto& b : c.bins) {
    if (b.grasps == 0) continue;
    std::printf("%.1f-%.1f      %8d %14.3f %12.3f\n", b.q_from, b.q_to, b.grasps, b.mean_predicted, b.actual_share);
  }
  std::printf("%-12s %8s %10s %12s\n", "primitive", "attempts", "success", "two or more");
  for (int p = 0; p < grasp_primitive_count; ++p) {
    const PrimitiveCounts& n = c.primitives[static_cast<std::size_t>(p)];
    std::printf("%-12s %8d %9.1f%% %11.1f%%\n", std::string(to_string(static_cast<Primitive>(p))).c_str(), n.attempts,
                n.attempts ? 100.0 * n.successes / n.attempts : 0.0, n.successes ? 100.0 * n.several / n.successes : 0.0);
  }
  if (o.json) {
    nlohmann::json out = c.to_json();
    out["db"] = o.db;
    out["model"] = o.model;
    std::cout << out.dump() << std::endl;
  }
  return 0;
}

struct TransitionEvalOptions {
  std::vector<std::string> dbs, models;
  std::string out;
  bool experiment = false;  // `experiment transition`: result.json in --out for the report
  TransitionEvalConfig config;
  double change_threshold_mm = 1000.0 * TransitionPatchConfig{}.change_threshold_m;
  bool all_pairs = false;
  bool keep_unchanged_variance = false;
  bool json = false;
};

// One table row per predictor for a group of pairs.
void print_transition_table(const char* title, const TransitionEvalResult& result,
                            const std::function<const TransitionMetrics&(const TransitionMetricsReport&)>& group) {
  const TransitionMetrics& first = group(result.reports.front());
  std::printf("\n%s: %lld pairs, %lld valid pixels, %lld changed\n", title, static_cast<long long>(first.pairs),
              static_cast<long long>(first.pixels), static_cast<long long>(first.changed_pixels));
  std::printf("%-20s %9s %9s %9s %9s %7s %7s %9s %7s %9s\n", "predictor", "L1 chg", "RMSE chg", "L1 win", "RMSE win",
              "<=1sig", "<=2sig", "Spearman", "NLL", "ms/pred");
  for (std::size_t k = 0; k < result.names.size(); ++k) {
    const TransitionMetrics& m = group(result.reports[k]);
    const std::string spearman = m.spearman_sigma_error ? std::to_string(*m.spearman_sigma_error).substr(0, 6) : "-";
    std::printf("%-20s %9.2f %9.2f %9.2f %9.2f %7.3f %7.3f %9s %7.2f %9.2f\n", result.names[k].c_str(), m.l1_mm_changed,
                m.rmse_mm_changed, m.l1_mm_window, m.rmse_mm_window, m.within_1sigma, m.within_2sigma, spearman.c_str(),
                m.nll_mm, result.ms_per_prediction[k]);
  }
}

int eval_transition(const TransitionEvalOptions& o, const Invocation& invocation) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<NamedTransitionModel> models;
  for (const std::string& file : o.models) {
    TransitionModelHandle model = TransitionModelHandle::load(file);
    std::string name = to_string(model.config().architecture);
    for (const auto& m : models) {
      if (m.name == name) name = std::filesystem::path(file).stem().string();
    }
    models.push_back({name, model});
  }
  TransitionEvalConfig config = o.config;
  config.patch.change_threshold_m = o.change_threshold_mm / 1000.0;
  if (o.keep_unchanged_variance) config.patch.zero_variance_where_unchanged = false;
  std::string sources;
  for (const auto& db : o.dbs) sources += (sources.empty() ? "" : " + ") + db;
  std::fprintf(stderr, "loading window pairs from %s ...\n", sources.c_str());
  const TransitionPairs pairs = transition_pairs_from_datasets(o.dbs, models.front().model.config());
  const TransitionPairs held_out = o.all_pairs ? pairs : held_out_pairs(pairs, models);
  std::fprintf(stderr, "%zu %s; predicting with N = %d ...\n", held_out.size(),
               o.all_pairs ? "pairs (all of the databases)" : "held-out pairs (the validation episodes of the training runs)",
               config.samples);
  ProgressReporter progress({"pairs", static_cast<long long>(held_out.size()), 0, stderr_is_terminal()});
  config.on_pair = [&](std::size_t done, std::size_t total) {
    if (done % std::max<std::size_t>(1, total / 20) != 0 && done != total) return;  // about 20 lines in a log
    progress.set_total(static_cast<long long>(total));
    progress.update(static_cast<long long>(done));
  };
  const TransitionEvalResult result = evaluate_transition_models(held_out, models, config);
  std::printf("%zu %s from %s; errors in mm, calibration of sigma (+1 mm floor), NLL in nats (mm); \"patched\": what the "
              "loop patches (changed above %.2f mm, sigma^2 %s elsewhere)\n",
              result.pairs, o.all_pairs ? "pairs (all)" : "held-out pairs", sources.c_str(), o.change_threshold_mm,
              config.patch.zero_variance_where_unchanged ? "0" : "kept");
  print_transition_table("all pairs", result, [](const TransitionMetricsReport& r) -> const TransitionMetrics& { return r.all; });
  print_transition_table("successful grasps", result,
                         [](const TransitionMetricsReport& r) -> const TransitionMetrics& { return r.successful_grasps; });
  print_transition_table("failed grasps", result,
                         [](const TransitionMetricsReport& r) -> const TransitionMetrics& { return r.failed_grasps; });
  print_transition_table("shifts", result, [](const TransitionMetricsReport& r) -> const TransitionMetrics& { return r.shifts; });
  if (!o.out.empty()) {
    std::filesystem::create_directories(o.out);
    const std::string grid = (std::filesystem::path(o.out) / "transition-grid.png").string();
    write_rgb_png(grid, result.grid.image);
    write_file_atomically(std::filesystem::path(o.out) / "transition-eval.json", result.to_json().dump(2) + "\n");
    std::string labels;
    for (const auto& l : result.grid.column_labels) labels += (labels.empty() ? "" : " | ") + l;
    std::printf("wrote %s (columns: %s; sigma blue 0 to red %.1f mm) and transition-eval.json\n", grid.c_str(),
                labels.c_str(), 1000 * result.grid_sigma_max_m);
  }
  nlohmann::json out = result.to_json();
  out["all_pairs"] = o.all_pairs;
  out["databases"] = o.dbs;
  out["change_threshold_mm"] = o.change_threshold_mm;
  out["zero_variance_where_unchanged"] = config.patch.zero_variance_where_unchanged;
  if (o.experiment && !o.out.empty()) {
    out["seed"] = config.seed;
    out["pictures"] = {{"transition-grid.png", "held-out examples (Fig. 5): columns as printed above; σ blue (0) to red"}};
    stamp_experiment(out, "transition", invocation.command_line, start);
    write_result_json(o.out, out);
  }
  if (o.json) std::cout << out.dump() << std::endl;
  return 0;
}

}  // namespace

void add_eval_commands(CLI::App& app, Commands& commands) {
  auto* eval = app.add_subcommand("eval", "evaluate a policy");
  eval->require_subcommand(1);

  auto gr = std::make_shared<GraspRateOptions>();
  auto* gr_cmd = eval->add_subcommand("grasp-rate", "grasp N objects out of the bin without replacement");
  gr->scene.add_to(*gr_cmd, "mixed", 25);
  ModelOptionSet models;
  models.model_default = nullptr;
  models.transition = models.alpha = models.samples = false;
  gr->policy.add_to(*gr_cmd, "single", models);
  gr_cmd->add_option("--grasps", gr->config.grasps, "objects to take out per episode")->check(CLI::Range(1, 500))->capture_default_str();
  gr_cmd->add_option("--episodes", gr->config.episodes, "episodes (seeds seed, seed+1, ...)")->check(CLI::Range(1, 100000))->capture_default_str();
  gr_cmd->add_option("--failures", gr->failures, "write a picture of every failed grasp, a grid and a JSON list here");
  add_json_flag(*gr_cmd, gr->json);
  commands.push_back({gr_cmd, [gr](const Invocation&) { return eval_grasp_rate(*gr); }});

  auto tc = std::make_shared<TypeCalibrationOptions>();
  auto* tc_cmd = eval->add_subcommand("type-calibration",
                                      "M's predicted share of two-or-more grasps against the actual one, per primitive too");
  tc_cmd->add_option("--db", tc->db, "dataset (held out from M's training, for an honest figure)")
      ->required()->check(existing_dataset());
  tc_cmd->add_option("--model", tc->model, "manipulation model")->required()->check(CLI::ExistingFile);
  tc_cmd->add_option("--bins", tc->bins, "bins of the predicted share")->check(CLI::Range(1, 100))->capture_default_str();
  add_json_flag(*tc_cmd, tc->json);
  commands.push_back({tc_cmd, [tc](const Invocation&) { return eval_type_calibration(*tc); }});

  add_transition_evaluation(*eval, commands, false);
}

void add_transition_evaluation(CLI::App& parent, Commands& commands, bool experiment) {
  auto t = std::make_shared<TransitionEvalOptions>();
  t->experiment = experiment;
  auto* t_cmd = parent.add_subcommand("transition", experiment ? "the held-out transition table and the Fig. 5 grid, "
                                                                 "result.json in --out (= eval transition)"
                                                               : "transition models vs baselines on held-out pairs");
  t_cmd->add_option("--db", t->dbs, "datasets: the models' training data (their validation episodes), or with --all "
                                    "datasets they never saw")
      ->required()->check(existing_dataset());
  t_cmd->add_flag("--all", t->all_pairs, "evaluate every pair of the databases, not only the training runs' validation episodes");
  t_cmd->add_option("--change-threshold-mm", t->change_threshold_mm,
                    "the patched rows: a pixel changed where the prediction differs from before by more than this")
      ->check(CLI::Range(0.0, 1000.0))->capture_default_str();
  t_cmd->add_flag("--keep-unchanged-variance", t->keep_unchanged_variance,
                  "the patched rows: keep T's sigma^2 where the prediction is not patched (default: 0 there)");
  t_cmd->add_option("--models", t->models, "transition model files")->required()->check(CLI::ExistingFile);
  t_cmd->add_option("--out", t->out, "folder for the picture grid and the metrics JSON");
  t_cmd->add_option("--pairs", t->config.max_pairs, "at most this many held-out pairs (0: all)")
      ->check(CLI::Range(0, 100000000))->capture_default_str();
  t_cmd->add_option("--samples", t->config.samples, "N latent samples per prediction")->check(CLI::Range(2, 1000))->capture_default_str();
  t_cmd->add_option("--grid-rows", t->config.grid_examples, "examples in the picture grid")->check(CLI::Range(0, 64))->capture_default_str();
  t_cmd->add_option("--seed", t->config.seed, "seed of the latent samples")->capture_default_str();
  add_json_flag(*t_cmd, t->json);
  commands.push_back({t_cmd, [t](const Invocation& invocation) { return eval_transition(*t, invocation); }});
}

}  // namespace pickahead::cli
