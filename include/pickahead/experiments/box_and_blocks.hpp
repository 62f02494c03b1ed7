#pragma once
// The Box and Blocks Test of the paper (IV-B): the acting loop (agent/acting_loop.hpp) for a fixed robot
// time, moving objects from one bin to the other and switching bins when one is empty.

#include <cstdint>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pickahead/agent/acting_loop.hpp"
#include "pickahead/agent/policy.hpp"
#include "pickahead/robot/robot.hpp"
#include "pickahead/stats/summary.hpp"

namespace pickahead {

struct EpisodeResult {
  std::string policy;
  std::string prediction;   // the loop's predictor (a transition model file, "nothing", "removed"); empty: none
  std::string objects;
  int count = 0;
  std::uint64_t seed = 0;
  double duration_s = 0.0;
  int picks = 0;            // objects that came to rest in the other bin (ground truth)
  int grasp_attempts = 0;   // executed grasps
  int grasp_successes = 0;  // grasps the robot measured as holding an object
  int shifts = 0;
  int images = 0;
  int predicted_actions = 0;  // actions chosen on a predicted image (no new image before them)
  int blind_grasps = 0;       // grasps chosen on a predicted image
  // By prediction step t (index; 0: on a measured image): grasps executed and how many succeeded.
  std::vector<int> grasp_attempts_by_step;
  std::vector<int> grasp_successes_by_step;
  int refused = 0;          // actions refused for a wall collision (cost no robot time)
  int bin_switches = 0;
  int objects_lost = 0;
  int physics_resets = 0;
  double robot_time_s = 0.0;
  double wall_time_s = 0.0;

  double grasp_rate() const { return grasp_attempts ? static_cast<double>(grasp_successes) / grasp_attempts : 0.0; }
  // Picks per hour over the test's duration (the paper: count / 120 s * 3600).
  double pph() const { return duration_s > 0 ? picks * 3600.0 / duration_s : 0.0; }
  nlohmann::json to_json() const;
};

struct EpisodeLimits {
  double duration_s = 120.0;        // robot time
  int max_refusals_per_image = 20;  // then a new image is taken
  // With a predictor: a new image instead of an action on a predicted state whose sigma_a^2 exceeds this.
  double image_above_sigma2 = std::numeric_limits<double>::infinity();
};

// Runs one episode on `robot` from its current state, starting in bin 0 (the loop's settings from `limits`).
// With a `predictor` (prediction/prediction_config.hpp), states after actions are predicted instead of
// measured as it and limits.image_above_sigma2 allow (picking without looking, paper III-E).
EpisodeResult run_episode(Robot& robot, Policy& policy, const EpisodeLimits& limits, std::mt19937_64& rng,
                          ObservationPredictor* predictor = nullptr, LoopObserver* observer = nullptr);

// Grasp rate by prediction step over episodes (pooled: successes / attempts per step; null for no attempts).
nlohmann::json grasp_rate_by_step_json(const std::vector<EpisodeResult>& episodes);

// The JSON of a paired difference: {"pairs", "mean", "stderr", "ci95": [low, high]}.
nlohmann::json to_json(const stats::PairedDifference& difference);

// Episodes without and with prediction on the same seeds (in the same order): a table of both and the
// paired PPH gain, for people; and as JSON ("without", "with", "pph_gain", "grasp_rate_change", "images_saved").
std::string prediction_gain_table(const std::vector<EpisodeResult>& without, const std::vector<EpisodeResult>& with);
nlohmann::json prediction_gain_json(const std::vector<EpisodeResult>& without, const std::vector<EpisodeResult>& with);

// A plain-text table of the episodes and their mean +- standard error, for people.
std::string summary_table(const std::vector<EpisodeResult>& episodes);
// One JSON object with the fields of a single episode (one episode) or their aggregates (several).
nlohmann::json summary_json(const std::vector<EpisodeResult>& episodes);

}  // namespace pickahead
