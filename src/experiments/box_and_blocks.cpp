#include "pickahead/experiments/box_and_blocks.hpp"

#include <chrono>
#include <cstdio>
#include <stdexcept>
#include <sstream>

#include "pickahead/agent/acting_loop.hpp"

namespace pickahead {

nlohmann::json EpisodeResult::to_json() const {
  return {{"policy", policy},
          {"prediction", prediction},
          {"objects", objects},
          {"count", count},
          {"seed", seed},
          {"duration_s", duration_s},
          {"picks", picks},
          {"grasp_attempts", grasp_attempts},
          {"grasp_successes", grasp_successes},
          {"grasp_rate", grasp_rate()},
          {"shifts", shifts},
          {"images", images},
          {"predicted_actions", predicted_actions},
          {"blind_grasps", blind_grasps},
          {"grasp_attempts_by_step", grasp_attempts_by_step},
          {"grasp_rate_by_step", grasp_rate_by_step_json({*this})},
          {"refused", refused},
          {"bin_switches", bin_switches},
          {"objects_lost", objects_lost},
          {"physics_resets", physics_resets},
          {"robot_time_s", robot_time_s},
          {"pph", pph()},
          {"wall_time_s", wall_time_s}};
}

EpisodeResult run_episode(Robot& robot, Policy& policy, const EpisodeLimits& limits, std::mt19937_64& rng,
                          ObservationPredictor* predictor, LoopObserver* observer) {
  const auto start = std::chrono::steady_clock::now();
  LoopSettings settings;
  settings.duration_s = limits.duration_s;
  settings.max_refusals_per_image = limits.max_refusals_per_image;
  settings.image_above_sigma2 = limits.image_above_sigma2;
  const LoopResult loop = run_acting_loop(robot, policy, settings, rng, observer, predictor);
  EpisodeResult result;
  result.policy = policy.name();
  result.duration_s = limits.duration_s;
  result.picks = loop.picks;
  result.grasp_attempts = loop.grasp_attempts;
  result.grasp_successes = loop.grasp_successes;
  result.shifts = loop.shifts;
  result.images = loop.images;
  result.predicted_actions = loop.predicted_actions;
  result.blind_grasps = loop.blind_grasps();
  result.grasp_attempts_by_step = loop.grasp_attempts_by_step;
  result.grasp_successes_by_step = loop.grasp_successes_by_step;
  result.refused = loop.refused;
  result.bin_switches = loop.bin_switches;
  result.objects_lost = loop.objects_lost;
  result.physics_resets = loop.physics_resets;
  result.robot_time_s = loop.robot_time_s;
  result.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

nlohmann::json grasp_rate_by_step_json(const std::vector<EpisodeResult>& episodes) {
  std::vector<int> attempts, successes;
  for (const EpisodeResult& e : episodes) {
    if (attempts.size() < e.grasp_attempts_by_step.size()) {
      attempts.resize(e.grasp_attempts_by_step.size(), 0);
      successes.resize(e.grasp_attempts_by_step.size(), 0);
    }
    for (std::size_t t = 0; t < e.grasp_attempts_by_step.size(); ++t) {
      attempts[t] += e.grasp_attempts_by_step[t];
      successes[t] += e.grasp_successes_by_step[t];
    }
  }
  nlohmann::json rates = nlohmann::json::array();
  for (std::size_t t = 0; t < attempts.size(); ++t) {
    rates.push_back(attempts[t] ? nlohmann::json(static_cast<double>(successes[t]) / attempts[t]) : nlohmann::json());
  }
  return rates;
}

nlohmann::json to_json(const stats::PairedDifference& d) {
  return {{"pairs", d.pairs}, {"mean", d.mean}, {"stderr", d.stderr_}, {"ci95", {d.ci95_low, d.ci95_high}}};
}

namespace {

std::vector<double> field(const std::vector<EpisodeResult>& episodes, double (*get)(const EpisodeResult&)) {
  std::vector<double> v;
  for (const auto& e : episodes) v.push_back(get(e));
  return v;
}

double get_rate(const EpisodeResult& e) { return e.grasp_rate(); }
double get_picks(const EpisodeResult& e) { return e.picks; }
double get_pph(const EpisodeResult& e) { return e.pph(); }
double get_attempts(const EpisodeResult& e) { return e.grasp_attempts; }
double get_images(const EpisodeResult& e) { return e.images; }
double get_blind(const EpisodeResult& e) { return e.blind_grasps; }
double get_wall(const EpisodeResult& e) { return e.wall_time_s; }

}  // namespace

std::string summary_table(const std::vector<EpisodeResult>& episodes) {
  std::ostringstream out;
  char line[256];
  std::snprintf(line, sizeof line, "%-10s %-7s %5s %6s %8s %7s %6s %7s %6s %7s %7s %8s\n", "policy", "objects", "count",
                "seed", "attempts", "rate", "picks", "images", "blind", "refused", "pph", "wall_s");
  out << line;
  for (const auto& e : episodes) {
    std::snprintf(line, sizeof line, "%-10s %-7s %5d %6llu %8d %6.1f%% %6d %7d %6d %7d %7.0f %8.2f\n", e.policy.c_str(),
                  e.objects.c_str(), e.count, static_cast<unsigned long long>(e.seed), e.grasp_attempts,
                  100 * e.grasp_rate(), e.picks, e.images, e.blind_grasps, e.refused, e.pph(), e.wall_time_s);
    out << line;
  }
  if (episodes.size() > 1) {
    const auto rate = stats::mean_stderr(field(episodes, get_rate));
    const auto picks = stats::mean_stderr(field(episodes, get_picks));
    const auto pph = stats::mean_stderr(field(episodes, get_pph));
    std::snprintf(line, sizeof line,
                  "mean +- standard error over %zu episodes: grasp rate %.1f +- %.1f %%, picks %.1f +- %.1f, "
                  "%.0f +- %.0f PPH\n",
                  episodes.size(), 100 * rate.mean, 100 * rate.stderr_, picks.mean, picks.stderr_, pph.mean, pph.stderr_);
    out << line;
  }
  return out.str();
}

nlohmann::json summary_json(const std::vector<EpisodeResult>& episodes) {
  if (episodes.size() == 1) return episodes.front().to_json();
  nlohmann::json j;
  if (!episodes.empty()) {
    j["policy"] = episodes.front().policy;
    j["objects"] = episodes.front().objects;
    j["count"] = episodes.front().count;
    j["duration_s"] = episodes.front().duration_s;
  }
  j["episodes"] = episodes.size();
  nlohmann::json seeds = nlohmann::json::array();
  for (const auto& e : episodes) seeds.push_back(e.seed);
  j["seeds"] = seeds;
  j["grasp_rate_by_step"] = grasp_rate_by_step_json(episodes);
  nlohmann::json attempts = nlohmann::json::array();
  for (std::size_t t = 0; t < j["grasp_rate_by_step"].size(); ++t) {
    int sum = 0;
    for (const auto& e : episodes) sum += t < e.grasp_attempts_by_step.size() ? e.grasp_attempts_by_step[t] : 0;
    attempts.push_back(sum);
  }
  j["grasp_attempts_by_step"] = attempts;
  const std::pair<const char*, double (*)(const EpisodeResult&)> fields[] = {
      {"grasp_rate", get_rate}, {"picks", get_picks},   {"pph", get_pph},
      {"grasp_attempts", get_attempts}, {"images", get_images}, {"blind_grasps", get_blind},
      {"wall_time_s", get_wall}};
  for (const auto& [name, get] : fields) {
    const auto m = stats::mean_stderr(field(episodes, get));
    j[name] = m.mean;
    j[std::string(name) + "_stderr"] = m.stderr_;
  }
  int lost = 0;
  nlohmann::json runs = nlohmann::json::array();
  for (const auto& e : episodes) {
    runs.push_back(e.to_json());
    lost += e.objects_lost;
  }
  j["objects_lost"] = lost;  // in all episodes together
  j["runs"] = runs;
  return j;
}

namespace {

void check_same_seeds(const std::vector<EpisodeResult>& without, const std::vector<EpisodeResult>& with) {
  bool same = without.size() == with.size();
  for (std::size_t k = 0; same && k < without.size(); ++k) same = without[k].seed == with[k].seed;
  if (!same) throw std::invalid_argument("prediction gain: the runs with and without prediction are not on the same seeds");
}

}  // namespace

std::string prediction_gain_table(const std::vector<EpisodeResult>& without, const std::vector<EpisodeResult>& with) {
  check_same_seeds(without, with);
  std::ostringstream out;
  char line[256];
  std::snprintf(line, sizeof line, "%6s | %8s %7s %7s | %8s %7s %7s %6s | %6s\n", "seed", "pph", "rate", "images",
                "pph", "rate", "images", "blind", "gain");
  out << "         without prediction     |  with prediction                 |\n" << line;
  for (std::size_t k = 0; k < with.size(); ++k) {
    const EpisodeResult &a = without[k], &b = with[k];
    std::snprintf(line, sizeof line, "%6llu | %8.0f %6.1f%% %7d | %8.0f %6.1f%% %7d %6d | %+6.0f\n",
                  static_cast<unsigned long long>(a.seed), a.pph(), 100 * a.grasp_rate(), a.images, b.pph(),
                  100 * b.grasp_rate(), b.images, b.blind_grasps, b.pph() - a.pph());
    out << line;
  }
  const auto a = stats::mean_stderr(field(without, get_pph)), b = stats::mean_stderr(field(with, get_pph));
  const stats::PairedDifference gain = stats::paired_difference(field(without, get_pph), field(with, get_pph));
  std::snprintf(line, sizeof line,
                "PPH %.0f +- %.0f without, %.0f +- %.0f with prediction: gain %+.0f +- %.0f PPH (paired, 95 %% CI "
                "[%+.0f, %+.0f], %d seeds)\n",
                a.mean, a.stderr_, b.mean, b.stderr_, gain.mean, gain.stderr_, gain.ci95_low, gain.ci95_high, gain.pairs);
  out << line;
  return out.str();
}

nlohmann::json prediction_gain_json(const std::vector<EpisodeResult>& without, const std::vector<EpisodeResult>& with) {
  check_same_seeds(without, with);
  return {{"without", summary_json(without)},
          {"with", summary_json(with)},
          {"pph_gain", to_json(stats::paired_difference(field(without, get_pph), field(with, get_pph)))},
          {"grasp_rate_change", to_json(stats::paired_difference(field(without, get_rate), field(with, get_rate)))},
          {"images_saved", to_json(stats::paired_difference(field(with, get_images), field(without, get_images)))}};
}

}  // namespace pickahead
