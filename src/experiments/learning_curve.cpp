#include "pickahead/experiments/learning_curve.hpp"

#include "pickahead/plot/plot.hpp"

namespace pickahead {

std::vector<LearningCurvePoint> learning_curve(const Dataset& dataset, int block_actions) {
  std::vector<LearningCurvePoint> curve;
  LearningCurvePoint block;
  std::int64_t n = 0;
  double epsilon_sum = 0.0;
  int in_block = 0;
  for (const ActionRecord& a : dataset.actions()) {
    ++n;
    ++in_block;
    epsilon_sum += a.epsilon.value_or(0.0);
    if (is_grasp(a.action.primitive) && !a.outcome.refused_collision) {
      const bool success = a.outcome.reward > 0.5;
      ++block.grasps;
      block.successes += success;
      if (a.policy == "greedy") {
        ++block.greedy_grasps;
        block.greedy_successes += success;
      }
    }
    if (in_block == block_actions) {
      block.actions_end = n;
      block.mean_epsilon = epsilon_sum / in_block;
      curve.push_back(block);
      block = {};
      epsilon_sum = 0.0;
      in_block = 0;
    }
  }
  if (in_block > 0) {
    block.actions_end = n;
    block.mean_epsilon = epsilon_sum / in_block;
    curve.push_back(block);
  }
  return curve;
}

nlohmann::json learning_curve_json(const std::vector<LearningCurvePoint>& curve) {
  nlohmann::json points = nlohmann::json::array();
  for (const auto& p : curve) {
    points.push_back({{"actions", p.actions_end},
                      {"grasps", p.grasps},
                      {"grasp_rate", p.grasps ? static_cast<double>(p.successes) / p.grasps : 0.0},
                      {"greedy_grasps", p.greedy_grasps},
                      {"greedy_grasp_rate", p.greedy_grasps ? static_cast<double>(p.greedy_successes) / p.greedy_grasps : 0.0},
                      {"mean_epsilon", p.mean_epsilon}});
  }
  return points;
}

std::string learning_curve_svg(const std::vector<LearningCurvePoint>& curve, const std::string& title) {
  PlotSeries all{"grasp rate, all grasps", {}, {}, "#1f77b4"};
  PlotSeries greedy{"grasp rate, greedy grasps only", {}, {}, "#d62728"};
  PlotSeries epsilon{"mean epsilon", {}, {}, "#7f7f7f"};
  for (const auto& p : curve) {
    const double x = static_cast<double>(p.actions_end);
    if (p.grasps > 0) {
      all.x.push_back(x);
      all.y.push_back(static_cast<double>(p.successes) / p.grasps);
    }
    if (p.greedy_grasps >= 10) {  // fewer are noise
      greedy.x.push_back(x);
      greedy.y.push_back(static_cast<double>(p.greedy_successes) / p.greedy_grasps);
    }
    epsilon.x.push_back(x);
    epsilon.y.push_back(p.mean_epsilon);
  }
  PlotOptions options;
  options.title = title;
  options.x_label = "actions collected";
  options.y_label = "grasp rate per block";
  return line_plot_svg({all, greedy, epsilon}, options);
}

}  // namespace pickahead
