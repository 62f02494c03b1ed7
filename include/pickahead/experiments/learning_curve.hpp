#pragma once
// The learning curve of a collection: grasp rate per block of collected actions, over all grasps and
// over the greedy (non-exploring) grasps only.

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pickahead/data/dataset.hpp"

namespace pickahead {

struct LearningCurvePoint {
  std::int64_t actions_end = 0;  // actions collected at the end of the block
  int grasps = 0, successes = 0;
  int greedy_grasps = 0, greedy_successes = 0;
  double mean_epsilon = 0.0;
};

std::vector<LearningCurvePoint> learning_curve(const Dataset& dataset, int block_actions);
nlohmann::json learning_curve_json(const std::vector<LearningCurvePoint>& curve);
std::string learning_curve_svg(const std::vector<LearningCurvePoint>& curve, const std::string& title);

}  // namespace pickahead
