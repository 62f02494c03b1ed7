// pickahead experiment grasp-rate-vs-step: the grasp rate and sigma_a^2 over the prediction step, the
// fit, t* of eq. 9 and sigma_image^2 (paper IV-B, Fig. 7).

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "command.hpp"
#include "options.hpp"
#include "pickahead/prediction/prediction_config.hpp"
#include "pickahead/core/atomic_file.hpp"
#include "pickahead/core/config.hpp"
#include "pickahead/core/progress.hpp"
#include "pickahead/core/resumable_results.hpp"
#include "pickahead/experiments/grasp_rate_vs_step.hpp"

namespace pickahead::cli {

namespace {

struct GraspRateVsStepOptions {
  SceneOptions scene;
  ModelOptions models;  // M, T, --policy-config, --alpha, --samples (also the Monte-Carlo particles)
  std::string out;
  std::vector<std::string> records;  // --records: analyse these instead of running
  std::string write_prediction_config;  // the derived sigma_image^2 with T into this prediction config
  bool calibration = false;  // `experiment calibration`: psi on the true state too, the calibration tables
  GraspRateVsStepConfig config;
  bool no_sigma_forms = false;
  bool json = false;

  // The experiment's settings: the options above, the policy (`single`) from the file and --alpha, N
  // from --samples.
  GraspRateVsStepConfig resolved() const {
    GraspRateVsStepConfig c = config;
    c.seed = scene.seed;
    c.object_count = scene.count;
    c.sigma_forms = !no_sigma_forms;
    c.record_truth = calibration;
    c.policy = models.policy(config.policy);
    c.policy.objective = GraspObjective::single;
    c.samples = models.prediction().samples;
    return c;
  }
};

void print_reliability(const char* name, const Reliability& table) {
  std::printf("%s: %d grasps, ECE %.3f\n  %-11s %6s %9s %8s\n", name, table.count, table.expected_calibration_error,
              "estimate", "count", "mean est", "rate");
  for (const ReliabilityBin& b : table.bins) {
    if (b.count == 0) continue;
    std::printf("  %.1f - %.1f   %6d %9.3f %8.3f\n", b.lower, b.upper, b.count, b.mean_estimate, b.success_rate);
  }
}

void print_analysis(const PredictionStepAnalysis& a) {
  std::printf("%4s %8s %16s %22s %8s %8s %8s %8s %8s\n", "t", "attempts", "grasp rate", "sigma_a^2", "objects",
              "psi", "lcb", "ECE psi", "ECE lcb");
  for (const StepStatistics& s : a.steps) {
    std::printf("%4d %8d %8.1f +- %4.1f %% %10.5f +- %8.5f %8.1f %8.3f %8.3f %8.3f %8.3f\n", s.step, s.attempts,
                100 * s.grasp_rate, 100 * s.grasp_rate_stderr, s.sigma_a2_mean, s.sigma_a2_stderr, s.objects_left_mean,
                s.estimated_reward_mean, s.lower_bound_mean, s.ece_psi, s.ece_lower_bound);
  }
  std::printf("\nfit (weighted by attempts): grasp rate = %.5f %+.5f t %+.6f t^2\n", a.fit[0], a.fit[1], a.fit[2]);
  std::printf("eq. 9 with t_G = %.1f s, t_I = %.1f s: t* = %.2f%s (%.0f PPH of the fit)\n", a.config.grasp_s,
              a.config.image_s, a.t_star, a.t_star_at_boundary ? " (at the largest step: eq. 9 still rises)" : "",
              a.pph_at_t_star);
  std::printf("sigma_a^2 fit (a t^b, log-log least squares over t >= 1, weighted by attempts): %.3g t^%.3f -> "
              "sigma_image^2 = %.4g\n\n",
              a.sigma_a2_power_a, a.sigma_a2_power_b, a.sigma_image2);
  print_reliability("reliability of psi, all grasps", a.psi_all);
  print_reliability("reliability of psi - alpha sigma_a, all grasps", a.lower_bound_all);
  print_reliability("reliability of psi, predicted states (t >= 1)", a.psi_predicted);
  print_reliability("reliability of psi - alpha sigma_a, predicted states", a.lower_bound_predicted);
  std::printf("alpha with the best calibration of psi - alpha sigma_a on predicted states: %.3g (ECE %.3f)\n\n",
              a.alpha_best_ece, a.ece_at_alpha_best);
  if (a.exact_vs_mc.count == 0) return;
  std::printf("sigma_a^2 forms at the chosen grasp vs the Monte-Carlo reference (means, reward^2)\n");
  std::printf("%4s %6s %11s %11s %11s %11s %9s %9s %9s\n", "t", "count", "eq. 6", "eq. 8 lit.", "shortcut", "MC",
              "6 / MC", "8 / MC", "short/MC");
  for (const StepStatistics& s : a.steps) {
    const SigmaFormMeans& f = s.sigma_forms;
    if (f.count == 0) continue;
    const auto ratio = [&](double v) { return f.mc > 0.0 ? v / f.mc : 0.0; };
    std::printf("%4d %6d %11.3g %11.3g %11.3g %11.3g %9.3g %9.3g %9.3g\n", s.step, f.count, f.exact, f.literal,
                f.shortcut, f.mc, ratio(f.exact), ratio(f.literal), ratio(f.shortcut));
  }
  for (const auto& [name, c] : {std::pair{"eq. 6", a.exact_vs_mc}, std::pair{"eq. 8 literal", a.literal_vs_mc},
                                std::pair{"shortcut", a.shortcut_vs_mc}}) {
    std::printf("%-14s vs MC over %d grasps: Pearson(sigma) %.3f, Spearman %.3f, mean sigma^2 ratio %.3g\n", name,
                c.count, c.pearson, c.spearman, c.ratio);
  }
  std::printf("scale on eq. 6 sigma_a that meets the MC reference on average: %.3g\n", a.sigma_scale_mc);
}

void print_sigma_calibration(const SigmaCalibration& c) {
  if (c.count == 0) return;
  std::printf("\nsigma_a against the error of psi on the true state (e = psi predicted - psi true), %d grasps on "
              "predicted states; calibrated: RMS e = RMS sigma_a, 68 %% within 1 sigma, 95 %% within 2\n", c.count);
  std::printf("%-14s %6s %12s %10s %10s %9s %9s\n", "group", "count", "RMS sigma_a", "RMS e", "mean |e|", "<=1sig", "<=2sig");
  const auto row = [](const std::string& name, const SigmaCalibrationGroup& g) {
    std::printf("%-14s %6d %12.4f %10.4f %10.4f %9.3f %9.3f\n", name.c_str(), g.count, g.rms_sigma_a, g.rms_error,
                g.mean_abs_error, g.within_1sigma, g.within_2sigma);
  };
  row("all", c.all);
  for (const auto& g : c.by_step) row("t = " + std::to_string(g.step), g);
  for (const auto& g : c.bins) {
    char name[48];
    std::snprintf(name, sizeof name, "sigma %.3f-%.3f", g.sigma_lower, g.sigma_upper);
    row(name, g);
  }
}

void print_result(const GraspRateVsStepResult& result, const GraspRateVsStepConfig& c, const GraspRateVsStepOptions& o) {
  const PredictionStepAnalysis& a = result.analysis;
  std::printf("grasp rate over the prediction step: %s x %d, %d grasps per episode, %d episodes from seed %llu, "
              "horizon H uniform in %d..%d, alpha %.3g, N = %d, T conditioned on the measured grasp outcome\n",
              o.scene.objects.c_str(), o.scene.count, c.grasps, result.episodes,
              static_cast<unsigned long long>(o.scene.seed), c.min_horizon, c.max_horizon, c.policy.lcb_alpha,
              c.samples);
  std::printf("%d grasp attempts, %d shifts, %d actions, %d images, grasp rate %.1f %%, %d physics resets\n\n",
              a.attempts, result.shifts, result.actions, result.images, 100 * a.grasp_rate, result.physics_resets);
  print_analysis(a);
}

void write_plot(const PredictionStepAnalysis& analysis, const std::string& folder) {
  std::filesystem::create_directories(folder);
  const std::string svg = (std::filesystem::path(folder) / "grasp-rate-vs-step.svg").string();
  char title[160];
  std::snprintf(title, sizeof title, "Grasp rate and sigma_a^2 over the prediction step (alpha %g, %d grasp attempts)",
                analysis.config.alpha, analysis.attempts);
  write_file_atomically(svg, prediction_step_svg(analysis, title));
  std::printf("wrote %s\n", svg.c_str());
}

// The loop's prediction settings from this run: T and the sigma_image^2 derived at this run's alpha, the
// other fields of the file (when it exists) kept. T's path is written relative to the file's folder when it lies in it.
void write_derived_prediction_config(const PredictionStepAnalysis& analysis, const GraspRateVsStepOptions& o) {
  const std::filesystem::path file(o.write_prediction_config);
  PredictionConfig config = read_prediction_config_if_present(file.string());
  const auto folder = std::filesystem::absolute(file).parent_path();
  const auto transition = std::filesystem::absolute(o.models.transition);
  config.transition = transition.parent_path() == folder ? transition.filename().string() : transition.string();
  config.sigma_image2 = analysis.sigma_image2;
  if (!folder.empty()) std::filesystem::create_directories(folder);
  write_file_atomically(file, config.to_json().dump(2) + "\n");
  std::printf("wrote %s: sigma_image^2 %.4g (at alpha %g), transition %s\n", file.string().c_str(),
              analysis.sigma_image2, analysis.config.alpha, config.transition.c_str());
}

// --records: the analysis of recorded grasps again (e.g. of several runs, or with other times).
int reanalyse_records(const GraspRateVsStepOptions& o, const Invocation& invocation) {
  std::vector<StepRecord> records;
  for (const std::string& file : o.records) {
    const std::vector<StepRecord> more = step_records_from_json(read_json_file(file));
    records.insert(records.end(), more.begin(), more.end());
  }
  StepAnalysisConfig config = o.config.analysis;
  config.alpha = o.resolved().policy.lcb_alpha;
  GraspRateVsStepResult result;
  result.analysis = analyse_prediction_steps(records, config);
  result.records = std::move(records);
  std::printf("%zu grasps from %zu record files (alpha %.3g for the lower bound's calibration)\n",
              result.records.size(), o.records.size(), config.alpha);
  print_analysis(result.analysis);
  const SigmaCalibration sigma = sigma_calibration(result.records);
  print_sigma_calibration(sigma);
  nlohmann::json out = result.analysis.to_json();
  out["sigma_calibration"] = sigma.to_json();
  out["records"] = o.records;
  stamp_experiment(out, o.calibration ? "calibration" : "grasp-rate-vs-step", invocation.command_line, std::nullopt);
  if (!o.out.empty()) {
    write_plot(result.analysis, o.out);
    write_result_json(o.out, out);
  }
  if (o.json) std::cout << out.dump() << std::endl;
  return 0;
}

int grasp_rate_vs_step_command(const GraspRateVsStepOptions& o, const Invocation& invocation) {
  if (!o.records.empty()) return reanalyse_records(o, invocation);
  const auto start = std::chrono::steady_clock::now();
  GraspRateVsStepConfig config = o.resolved();
  // Resume: the episodes of an interrupted run with the same settings are kept in OUT/partial.json, one
  // item per episode ("0", "1", ...: its records and counts).
  const nlohmann::json key = {{"seed", config.seed}, {"episodes", config.episodes}, {"grasps", config.grasps},
                              {"max_actions", config.max_actions}, {"objects", o.scene.objects}, {"count", o.scene.count},
                              {"model", o.models.manipulation}, {"transition", o.models.transition},
                              {"alpha", config.policy.lcb_alpha}, {"samples", config.samples},
                              {"horizons", {config.min_horizon, config.max_horizon}}, {"sigma_forms", config.sigma_forms},
                              {"truth", config.record_truth}, {"policy_config", o.models.policy_config}};
  ResumableResults store(o.out.empty() ? std::filesystem::path() : std::filesystem::path(o.out) / "partial.json", key);
  GraspRateVsStepResult saved;
  for (const nlohmann::json* episode; (episode = store.find(std::to_string(saved.episodes))) != nullptr;) {
    const std::vector<StepRecord> records = step_records_from_json(episode->at("records"));
    saved.records.insert(saved.records.end(), records.begin(), records.end());
    ++saved.episodes;
    saved.actions += episode->at("actions").get<int>();
    saved.images += episode->at("images").get<int>();
    saved.shifts += episode->at("shifts").get<int>();
    saved.physics_resets += episode->at("physics_resets").get<int>();
  }
  if (store.opened() == ResumableResults::Opened::resumed) {
    config.first_episode = saved.episodes;
    std::fprintf(stderr, "resuming after %d of %d episodes (%s)\n", saved.episodes, config.episodes, store.file().c_str());
  } else if (store.opened() == ResumableResults::Opened::other_settings) {
    std::fprintf(stderr, "%s holds a run of other settings: starting over\n", store.file().c_str());
  } else if (store.opened() == ResumableResults::Opened::unreadable) {
    std::fprintf(stderr, "%s cannot be read: starting over\n", store.file().c_str());
  }
  const auto merged = [&saved](const GraspRateVsStepResult& more) {
    GraspRateVsStepResult all = saved;
    all.records.insert(all.records.end(), more.records.begin(), more.records.end());
    all.episodes += more.episodes;
    all.actions += more.actions;
    all.images += more.images;
    all.shifts += more.shifts;
    all.physics_resets += more.physics_resets;
    return all;
  };
  ProgressReporter progress({"episodes", config.episodes, config.first_episode, stderr_is_terminal()});
  // What of this run's results so far (p.so_far) is in `store` already: the last episode is the rest.
  std::size_t stored_records = 0;
  int stored_actions = 0, stored_images = 0, stored_shifts = 0, stored_resets = 0;
  const auto checkpoint = [&](const GraspRateVsStepProgress& p) {
    progress.update(p.episode, std::to_string(p.attempts) + " grasp attempts");
    if (!p.so_far) return;
    const GraspRateVsStepResult& now = *p.so_far;
    const std::vector<StepRecord> records(now.records.begin() + static_cast<std::ptrdiff_t>(stored_records),
                                          now.records.end());
    store.add(std::to_string(p.episode - 1),
              {{"actions", now.actions - stored_actions}, {"images", now.images - stored_images},
               {"shifts", now.shifts - stored_shifts}, {"physics_resets", now.physics_resets - stored_resets},
               {"records", step_records_to_json(records)}});
    stored_records = now.records.size();
    stored_actions = now.actions;
    stored_images = now.images;
    stored_shifts = now.shifts;
    stored_resets = now.physics_resets;
  };
  GraspRateVsStepResult result = saved;
  if (config.first_episode < config.episodes) {
    result = merged(run_grasp_rate_vs_step(o.scene.robot_factory(), ManipulationModelHandle::load(o.models.manipulation),
                                           TransitionModelHandle::load(o.models.transition), config, checkpoint));
  }
  StepAnalysisConfig analysis = config.analysis;
  analysis.alpha = config.policy.lcb_alpha;
  result.analysis = analyse_prediction_steps(result.records, analysis);
  progress.finish();
  print_result(result, config, o);
  const SigmaCalibration sigma = sigma_calibration(result.records);
  print_sigma_calibration(sigma);
  nlohmann::json out = result.to_json();
  out["sigma_calibration"] = sigma.to_json();
  out["objects"] = o.scene.objects;
  out["count"] = o.scene.count;
  out["seed"] = o.scene.seed;
  out["model"] = o.models.manipulation;
  out["transition"] = o.models.transition;
  out["samples"] = config.samples;
  out["min_horizon"] = config.min_horizon;
  out["max_horizon"] = config.max_horizon;
  out["condition_on_outcome"] = true;
  stamp_experiment(out, o.calibration ? "calibration" : "grasp-rate-vs-step", invocation.command_line, start);
  if (!o.write_prediction_config.empty()) write_derived_prediction_config(result.analysis, o);
  if (!o.out.empty()) {
    write_plot(result.analysis, o.out);
    write_result_json(o.out, out);
    write_file_atomically(std::filesystem::path(o.out) / "records.json", step_records_to_json(result.records).dump() + "\n");
    std::printf("wrote result.json and records.json (every grasp) in %s\n", o.out.c_str());
    store.remove_file();
  }
  if (o.json) std::cout << out.dump() << std::endl;
  return 0;
}

// experiment grasp-rate-vs-step (Fig. 7), and with `calibration` experiment calibration: the same
// episodes with psi on the true state too, for the reliability of psi and of sigma_a at each step.
void add_grasp_rate_vs_step(CLI::App& experiment, Commands& commands, bool calibration) {
  auto o = std::make_shared<GraspRateVsStepOptions>();
  o->calibration = calibration;
  auto* cmd = calibration
                  ? experiment.add_subcommand("calibration", "reliability of the estimated reward psi and of sigma_a "
                                                             "at each prediction step (ECE; sigma_a against psi on the truth)")
                  : experiment.add_subcommand("grasp-rate-vs-step", "grasp rate and sigma_a^2 over the prediction step, "
                                                                    "t* (eq. 9) and sigma_image^2 (Fig. 7)");
  o->scene.add_to(*cmd, "mixed", 25);
  o->models.add_to(*cmd);
  cmd->add_option("--episodes", o->config.episodes, "episodes (seeds seed, seed+1, ...)")
      ->check(CLI::Range(1, 100000))->capture_default_str();
  cmd->add_option("--grasps", o->config.grasps, "successful grasps per episode")->check(CLI::Range(1, 500))->capture_default_str();
  cmd->add_option("--max-actions", o->config.max_actions, "executed actions per episode at most")
      ->check(CLI::Range(1, 100000))->capture_default_str();
  cmd->add_option("--min-horizon", o->config.min_horizon, "smallest H: predicted actions after an image")
      ->check(CLI::Range(0, 1000))->capture_default_str();
  cmd->add_option("--max-horizon", o->config.max_horizon, "largest H")->check(CLI::Range(0, 1000))->capture_default_str();
  cmd->add_flag("--no-sigma-forms", o->no_sigma_forms,
                "skip the other sigma_a forms and the Monte-Carlo reference (faster)");
  cmd->add_option("--records", o->records,
                  "analyse these records.json files of earlier runs (with --alpha of those runs) instead of running")
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", o->out, "folder for grasp-rate-vs-step.svg, result.json and records.json");
  cmd->add_option("--write-prediction-config", o->write_prediction_config,
                  "write T and the derived sigma_image^2 into this prediction config (e.g. models/prediction.json)");
  add_json_flag(*cmd, o->json);
  commands.push_back({cmd, [o](const Invocation& invocation) { return grasp_rate_vs_step_command(*o, invocation); }});
}

}  // namespace

void add_experiment_commands(CLI::App& app, Commands& commands) {
  auto* experiment = app.add_subcommand("experiment", "the paper's experiments");
  experiment->require_subcommand(1);

  add_grasp_rate_vs_step(*experiment, commands, false);
  add_grasp_rate_vs_step(*experiment, commands, true);

  add_planning_experiment(*experiment, commands);
  add_box_and_blocks_experiment(*experiment, commands);
  add_transition_evaluation(*experiment, commands, true);
  add_generalisation_experiment(*experiment, commands);
  add_timing_experiment(*experiment, commands);
  add_physics_experiment(*experiment, commands);
  add_experiment_list(*experiment, commands);
  describe_registered_experiments(*experiment);
}

}  // namespace pickahead::cli
