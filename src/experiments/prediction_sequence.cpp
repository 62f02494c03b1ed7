#include "pickahead/experiments/prediction_sequence.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include <stdexcept>

#include "pickahead/agent/acting_loop.hpp"
#include "pickahead/image/colormap.hpp"

#include "depth_difference.hpp"

namespace pickahead {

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
                   {"steps_since_image", s.steps_since_image},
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
    const std::vector<float> error = abs_depth_difference_m(s.truth, s.predicted);
    std::vector<float> sigma(s.variance_m2.size());
    std::transform(s.variance_m2.begin(), s.variance_m2.end(), sigma.begin(), [](float v) { return std::sqrt(v); });
    rows.push_back(hconcat({depth_to_grey(s.truth), depth_to_grey(s.predicted), colorize(error, w, h, 0.0, difference_picture_max_m),
                            colorize(sigma, w, h, 0.0, max_sigma)}));
  }
  return rows.empty() ? RgbImage{} : vconcat(rows);
}

namespace {

// Records each step with the true image after it, which the robot takes beside the loop's prediction.
class SequenceRecorder final : public LoopObserver {
 public:
  SequenceRecorder(Robot& robot, PredictionSequence& sequence) : robot_(robot), sequence_(sequence) {}
  void on_image(const Observation& measured) override {
    if (sequence_.measured.empty()) sequence_.measured = measured.image;
  }
  void on_step(const Step& step) override {
    if (step.after == nullptr) throw std::logic_error("predict_sequence: the loop made no state after a step");
    PredictionStep s;
    s.action = step.choice.action;
    s.estimated_reward = step.choice.estimated_reward.value_or(0.0);
    s.sigma_a = step.choice.estimated_sigma.value_or(0.0);
    s.true_reward = step.outcome.reward;
    s.steps_since_image = step.before->steps_since_image;
    s.truth = robot_.take_image(step.before->bin);
    s.predicted = step.after->image;
    s.variance_m2 = step.after->variance_m2;
    if (s.variance_m2.empty()) s.variance_m2.assign(s.predicted.data().size(), 0.0f);
    s.max_sigma_m = std::sqrt(step.after->max_variance_m2());
    s.l1_mm = mean_abs_difference_mm(s.predicted, s.truth);
    s.l1_mm_nothing_changes = mean_abs_difference_mm(sequence_.measured, s.truth);
    sequence_.steps.push_back(std::move(s));
  }

 private:
  Robot& robot_;
  PredictionSequence& sequence_;
};

}  // namespace

PredictionSequence predict_sequence(Robot& robot, const ManipulationModelHandle& manipulation,
                                    const TransitionModelHandle& transition, const PredictionSequenceConfig& config) {
  PredictionSequence sequence;
  LearnedPolicy policy(manipulation, config.policy);
  TransitionPredictor transition_predictor(transition, config.samples, config.seed);
  // T is conditioned on M's estimate, as without a new image the robot knows nothing better (paper III-B).
  TransitionStatePredictor predictor(transition_predictor, {config.steps, false});
  SequenceRecorder recorder(robot, sequence);
  LoopSettings settings;
  settings.bins = {config.bin};
  settings.max_actions = config.steps;
  settings.observe_after_last_action = true;  // the prediction after the last step is the point
  std::mt19937_64 rng(config.seed);
  run_acting_loop(robot, policy, settings, rng, &recorder, &predictor);
  return sequence;
}

}  // namespace pickahead
