#include "pickahead/experiments/prediction_sequence.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "pickahead/agent/reward_uncertainty.hpp"
#include "pickahead/image/colormap.hpp"

namespace pickahead {

namespace {

constexpr double error_picture_max_m = 0.02;  // |error| shown red from 20 mm on

double mean_abs_difference_mm(const OrthographicImage& a, const OrthographicImage& b) {
  double sum = 0.0;
  long long n = 0;
  for (std::size_t p = 0; p < a.data().size(); ++p) {
    if (a.data()[p] > 0.0f && b.data()[p] > 0.0f) {
      sum += std::abs(a.data()[p] - b.data()[p]);
      ++n;
    }
  }
  return n ? 1000.0 * sum / static_cast<double>(n) : 0.0;
}

}  // namespace

nlohmann::json PredictionSequence::to_json() const {
  nlohmann::json out = nlohmann::json::array();
  for (std::size_t t = 0; t < steps.size(); ++t) {
    const PredictionStep& s = steps[t];
    out.push_back({{"step", t + 1},
                   {"primitive", std::string(to_string(s.action.primitive))},
                   {"x_m", s.action.pose.x},
                   {"y_m", s.action.pose.y},
                   {"a_rad", s.action.pose.a},
                   {"estimated_reward", s.estimated_reward},
                   {"sigma_a", s.sigma_a},
                   {"true_reward", s.true_reward},
                   {"max_sigma_mm", 1000.0 * s.max_sigma_m},
                   {"l1_mm", s.l1_mm},
                   {"l1_mm_nothing_changes", s.l1_mm_nothing_changes}});
  }
  return {{"steps", out}};
}

RgbImage PredictionSequence::picture() const {
  double max_sigma = 1e-6;
  for (const auto& s : steps) max_sigma = std::max(max_sigma, s.max_sigma_m);
  std::vector<RgbImage> rows;
  for (const auto& s : steps) {
    const int w = s.truth.width(), h = s.truth.height();
    std::vector<float> error(s.truth.data().size(), 0.0f), sigma(s.variance_m2.size());
    for (std::size_t p = 0; p < error.size(); ++p) {
      if (s.truth.data()[p] > 0.0f && s.predicted.data()[p] > 0.0f) error[p] = std::abs(s.truth.data()[p] - s.predicted.data()[p]);
    }
    std::transform(s.variance_m2.begin(), s.variance_m2.end(), sigma.begin(), [](float v) { return std::sqrt(v); });
    rows.push_back(hconcat({depth_to_grey(s.truth), depth_to_grey(s.predicted), colorize(error, w, h, 0.0, error_picture_max_m),
                            colorize(sigma, w, h, 0.0, max_sigma)}));
  }
  return rows.empty() ? RgbImage{} : vconcat(rows);
}

PredictionSequence predict_sequence(Robot& robot, const ManipulationModelHandle& manipulation,
                                    const TransitionModelHandle& transition, const PredictionSequenceConfig& config) {
  PredictionSequence sequence;
  sequence.measured = robot.take_image(config.bin);
  PredictedState state = PredictedState::from_measurement(sequence.measured);
  TransitionPredictor predictor(transition, config.samples, config.seed);
  std::mt19937_64 rng(config.seed);
  const BinGeometry bin = robot.bin(config.bin);
  for (int t = 0; t < config.steps; ++t) {
    const RewardMaps maps = compute_reward_maps(manipulation, state.image, config.policy.maps);
    const auto decision = choose_from_maps(maps, state.image, bin, config.bin, config.policy, rng);
    if (!decision) break;
    PredictionStep step;
    step.action = decision->action;
    step.estimated_reward = decision->estimated_reward;
    const std::vector<float> sigma2 =
        reward_variance_exact(manipulation, state.image, state.variance_m2, config.policy.maps, {decision->index});
    step.sigma_a = std::sqrt(std::max(0.0f, sigma2.front()));
    // T is conditioned on M's estimate, as without a new image the robot knows nothing better (paper III-B).
    predictor.apply(state, step.action, step.estimated_reward);
    step.true_reward = robot.execute(step.action).reward;
    step.truth = robot.take_image(config.bin);
    step.predicted = state.image;
    step.variance_m2 = state.variance_m2;
    step.max_sigma_m = std::sqrt(state.max_variance_m2());
    step.l1_mm = mean_abs_difference_mm(step.predicted, step.truth);
    step.l1_mm_nothing_changes = mean_abs_difference_mm(sequence.measured, step.truth);
    sequence.steps.push_back(std::move(step));
  }
  return sequence;
}

}  // namespace pickahead
