#include "pickahead/experiments/box_and_blocks.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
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

MeanStderr mean_stderr(const std::vector<double>& values) {
  MeanStderr m;
  if (values.empty()) return m;
  for (const double v : values) m.mean += v;
  m.mean /= static_cast<double>(values.size());
  if (values.size() < 2) return m;
  double var = 0.0;
  for (const double v : values) var += (v - m.mean) * (v - m.mean);
  var /= static_cast<double>(values.size() - 1);
  m.stderr_ = std::sqrt(var / static_cast<double>(values.size()));
  return m;
}

nlohmann::json PairedDifference::to_json() const {
  return {{"pairs", pairs}, {"mean", mean}, {"stderr", stderr_}, {"ci95", {ci95_low, ci95_high}}};
}

double student_t95(int degrees_of_freedom) {
  // Two-sided 95 % quantiles for 1..30 degrees of freedom, then a few more.
  static constexpr double table[] = {12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
                                     2.201,  2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
                                     2.080,  2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042};
  if (degrees_of_freedom < 1) return std::numeric_limits<double>::infinity();
  if (degrees_of_freedom <= 30) return table[degrees_of_freedom - 1];
  if (degrees_of_freedom <= 40) return 2.021;
  if (degrees_of_freedom <= 60) return 2.000;
  if (degrees_of_freedom <= 120) return 1.980;
  return 1.960;
}

PairedDifference paired_difference(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) {
    throw std::invalid_argument("paired_difference: " + std::to_string(a.size()) + " values against " +
                                std::to_string(b.size()));
  }
  std::vector<double> differences;
  for (std::size_t k = 0; k < a.size(); ++k) differences.push_back(b[k] - a[k]);
  const MeanStderr m = mean_stderr(differences);
  PairedDifference d;
  d.pairs = static_cast<int>(a.size());
  d.mean = m.mean;
  d.stderr_ = m.stderr_;
  const double half = d.pairs > 1 ? student_t95(d.pairs - 1) * m.stderr_ : std::numeric_limits<double>::infinity();
  d.ci95_low = d.mean - half;
  d.ci95_high = d.mean + half;
  return d;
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
    const auto rate = mean_stderr(field(episodes, get_rate)), picks = mean_stderr(field(episodes, get_picks)),
               pph = mean_stderr(field(episodes, get_pph));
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
    const auto m = mean_stderr(field(episodes, get));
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
  const auto a = mean_stderr(field(without, get_pph)), b = mean_stderr(field(with, get_pph));
  const PairedDifference gain = paired_difference(field(without, get_pph), field(with, get_pph));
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
          {"pph_gain", paired_difference(field(without, get_pph), field(with, get_pph)).to_json()},
          {"grasp_rate_change", paired_difference(field(without, get_rate), field(with, get_rate)).to_json()},
          {"images_saved", paired_difference(field(with, get_images), field(without, get_images)).to_json()}};
}

}  // namespace pickahead
