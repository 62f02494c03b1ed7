#include "pickahead/experiments/grasp_rate.hpp"

#include "pickahead/experiments/box_and_blocks.hpp"
#include "pickahead/sim/sim_robot.hpp"

namespace pickahead {

int GraspRateResult::attempts() const {
  int n = 0;
  for (const auto& e : episodes) n += e.attempts;
  return n;
}

int GraspRateResult::successes() const {
  int n = 0;
  for (const auto& e : episodes) n += e.successes;
  return n;
}

double GraspRateResult::grasp_rate() const { return attempts() ? static_cast<double>(successes()) / attempts() : 0.0; }

nlohmann::json GraspRateResult::to_json() const {
  std::vector<double> rates;
  nlohmann::json runs = nlohmann::json::array();
  for (const auto& e : episodes) {
    rates.push_back(e.grasp_rate());
    runs.push_back({{"seed", e.seed}, {"attempts", e.attempts}, {"successes", e.successes}, {"shifts", e.shifts},
                    {"picks", e.picks}, {"grasp_rate", e.grasp_rate()}});
  }
  const MeanStderr m = mean_stderr(rates);
  return {{"policy", policy},       {"episodes", episodes.size()},      {"attempts", attempts()},
          {"successes", successes()}, {"grasp_rate", grasp_rate()},     {"grasp_rate_episode_mean", m.mean},
          {"grasp_rate_stderr", m.stderr_}, {"runs", runs}};
}

GraspRateResult run_grasp_rate(Policy& policy, const GraspRateConfig& config) {
  GraspRateResult result;
  result.policy = policy.name();
  for (int e = 0; e < config.episodes; ++e) {
    sim::SimConfig sim = config.sim;
    sim.seed = config.seed + static_cast<std::uint64_t>(e);
    sim::SimRobot robot(sim);
    std::mt19937_64 rng(sim.seed ^ 0x2545f4914f6cdd1dULL);
    policy.reset();
    GraspRateEpisode episode;
    episode.seed = sim.seed;
    for (int a = 0; a < config.max_actions && episode.successes < config.grasps; ++a) {
      const OrthographicImage image = robot.take_image(0);
      const auto action = policy.choose(image, robot.bin(0), 0, rng);
      if (!action) break;
      const Outcome outcome = robot.execute(*action);
      policy.observe(*action, outcome);
      if (outcome.refused_collision) continue;
      if (is_grasp(action->primitive)) {
        ++episode.attempts;
        episode.successes += outcome.reward > 0.5 ? 1 : 0;
        episode.picks += outcome.objects_moved_to_other_bin;
      } else {
        ++episode.shifts;
      }
    }
    result.episodes.push_back(episode);
  }
  return result;
}

}  // namespace pickahead
