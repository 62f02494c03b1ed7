#include "pickahead/experiments/box_and_blocks.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "pickahead/agent/acting_loop.hpp"

namespace pickahead {

nlohmann::json EpisodeResult::to_json() const {
  return {{"policy", policy},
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
          {"refused", refused},
          {"bin_switches", bin_switches},
          {"objects_lost", objects_lost},
          {"physics_resets", physics_resets},
          {"robot_time_s", robot_time_s},
          {"pph", pph()},
          {"wall_time_s", wall_time_s}};
}

EpisodeResult run_episode(Robot& robot, Policy& policy, const EpisodeLimits& limits, std::mt19937_64& rng) {
  const auto start = std::chrono::steady_clock::now();
  LoopSettings settings;
  settings.duration_s = limits.duration_s;
  settings.max_refusals_per_image = limits.max_refusals_per_image;
  const LoopResult loop = run_acting_loop(robot, policy, settings, rng);
  EpisodeResult result;
  result.policy = policy.name();
  result.duration_s = limits.duration_s;
  result.picks = loop.picks;
  result.grasp_attempts = loop.grasp_attempts;
  result.grasp_successes = loop.grasp_successes;
  result.shifts = loop.shifts;
  result.images = loop.images;
  result.predicted_actions = loop.predicted_actions;
  result.refused = loop.refused;
  result.bin_switches = loop.bin_switches;
  result.objects_lost = loop.objects_lost;
  result.physics_resets = loop.physics_resets;
  result.robot_time_s = loop.robot_time_s;
  result.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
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
double get_wall(const EpisodeResult& e) { return e.wall_time_s; }

}  // namespace

std::string summary_table(const std::vector<EpisodeResult>& episodes) {
  std::ostringstream out;
  char line[256];
  std::snprintf(line, sizeof line, "%-10s %-7s %5s %6s %8s %7s %6s %7s %7s %7s %8s\n", "policy", "objects", "count",
                "seed", "attempts", "rate", "picks", "images", "refused", "pph", "wall_s");
  out << line;
  for (const auto& e : episodes) {
    std::snprintf(line, sizeof line, "%-10s %-7s %5d %6llu %8d %6.1f%% %6d %7d %7d %7.0f %8.2f\n", e.policy.c_str(),
                  e.objects.c_str(), e.count, static_cast<unsigned long long>(e.seed), e.grasp_attempts,
                  100 * e.grasp_rate(), e.picks, e.images, e.refused, e.pph(), e.wall_time_s);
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
  const std::pair<const char*, double (*)(const EpisodeResult&)> fields[] = {
      {"grasp_rate", get_rate}, {"picks", get_picks},   {"pph", get_pph},
      {"grasp_attempts", get_attempts}, {"images", get_images}, {"wall_time_s", get_wall}};
  for (const auto& [name, get] : fields) {
    const auto m = mean_stderr(field(episodes, get));
    j[name] = m.mean;
    j[std::string(name) + "_stderr"] = m.stderr_;
  }
  nlohmann::json runs = nlohmann::json::array();
  for (const auto& e : episodes) runs.push_back(e.to_json());
  j["runs"] = runs;
  return j;
}

}  // namespace pickahead
