#include "pickahead/agent/acting_loop.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace pickahead {

Observation Observation::measured(OrthographicImage image, int bin, const BinGeometry& geometry, int image_number) {
  Observation observation;
  observation.image = std::move(image);
  observation.bin = bin;
  observation.bin_geometry = geometry;
  observation.image_number = image_number;
  return observation;
}

bool Observation::has_variance() const {
  return std::any_of(variance_m2.begin(), variance_m2.end(), [](float v) { return v > 0.0f; });
}

double Observation::max_variance_m2() const {
  return variance_m2.empty() ? 0.0 : static_cast<double>(*std::max_element(variance_m2.begin(), variance_m2.end()));
}

int LoopResult::blind_grasps() const {
  int blind = 0;
  for (std::size_t t = 1; t < grasp_attempts_by_step.size(); ++t) blind += grasp_attempts_by_step[t];
  return blind;
}

namespace {

// The loop's state between iterations; one object so that each step of the header comment is a method.
class ActingLoop {
 public:
  ActingLoop(Robot& robot, Policy& policy, const LoopSettings& settings, std::mt19937_64& rng, LoopObserver* observer,
             ObservationPredictor* predictor)
      : robot_(robot), policy_(policy), settings_(settings), rng_(rng), observer_(observer), predictor_(predictor),
        start_s_(robot.robot_time_s()), bins_(settings.bins) {
    if (bins_.empty()) {
      for (int b = 0; b < robot.bin_count(); ++b) bins_.push_back(b);
    }
    for (const int b : bins_) {
      if (b < 0 || b >= robot.bin_count()) {
        throw std::invalid_argument("run_acting_loop: bin " + std::to_string(b) + " is not one of the robot's " +
                                    std::to_string(robot.bin_count()) + " bins");
      }
    }
  }

  LoopResult run() {
    policy_.reset();
    while (!limits_reached()) {
      if (!state_ && !measure(bins_[bin_slot_])) break;
      if (!iterate()) break;
    }
    result_.robot_time_s = elapsed_s();
    return result_;
  }

 private:
  double elapsed_s() const { return robot_.robot_time_s() - start_s_; }
  // The action and success limits (the duration ends the loop where an image or action does not fit).
  bool limits_reached() const {
    return result_.actions >= settings_.max_actions || result_.grasp_successes >= settings_.stop_after_grasp_successes ||
           failed_grasps_in_a_row_ >= settings_.stop_after_failed_grasps_in_a_row;
  }
  const RobotTimeModel& time() const { return robot_.time_model(); }

  // Step 1; false when the duration leaves no time for the image.
  bool measure(int bin) {
    if (elapsed_s() + time().image_s > settings_.duration_s) return false;
    ++result_.images;
    state_ = Observation::measured(robot_.take_image(bin), bin, robot_.bin(bin), result_.images);
    if (observer_) observer_->on_image(*state_);
    return true;
  }

  // Steps 2-5 on the current state; false when the loop ends.
  bool iterate() {
    std::optional<Choice> choice;
    if (state_->is_predicted() || !bin_looks_empty(state_->image, state_->bin_geometry)) {
      choice = policy_.decide(*state_, rng_);
    }
    if (!choice) return no_action();
    empty_bins_in_a_row_ = 0;
    if (state_->is_predicted() && choice->estimated_sigma &&
        *choice->estimated_sigma * *choice->estimated_sigma > settings_.image_above_sigma2) {
      state_.reset();  // too uncertain to act on: look
      return true;
    }
    for (int refusals = 0; choice && refusals <= settings_.max_refusals_per_image; ++refusals) {
      if (elapsed_s() + time().cost_of(choice->action.primitive) > settings_.duration_s) {
        choice.reset();
        break;
      }
      const Outcome outcome = robot_.execute(choice->action);
      policy_.observe(choice->action, outcome);
      result_.objects_lost += outcome.objects_lost;
      if (outcome.refused_collision) {
        ++result_.refused;
        if (observer_) observer_->on_refused(*state_, *choice);
        choice = policy_.decide(*state_, rng_);
        continue;
      }
      executed(*choice, outcome);
      return true;
    }
    // Nothing executed: no time for the action, the policy found nothing after a refusal, or too many
    // refusals. Without an action, stop when no image and grasp fit any more; else look again.
    if (!choice && elapsed_s() + time().image_s + time().grasp_s > settings_.duration_s) return false;
    state_.reset();
    return true;
  }

  // Step 3.
  bool no_action() {
    if (state_->is_predicted()) {  // a prediction never says "empty": measure
      state_.reset();
      return true;
    }
    if (++empty_bins_in_a_row_ >= static_cast<int>(bins_.size())) return false;
    bin_slot_ = (bin_slot_ + 1) % bins_.size();
    ++result_.bin_switches;
    state_.reset();
    return true;
  }

  // Step 5.
  void executed(const Choice& choice, const Outcome& outcome) {
    const bool predicted = state_->is_predicted();
    result_.physics_resets += outcome.physics_reset ? 1 : 0;
    result_.predicted_actions += predicted ? 1 : 0;
    if (is_grasp(choice.action.primitive)) {
      const bool success = outcome.reward > 0.5;
      ++result_.grasp_attempts;
      result_.grasp_successes += success ? 1 : 0;
      failed_grasps_in_a_row_ = success ? 0 : failed_grasps_in_a_row_ + 1;
      const auto t = static_cast<std::size_t>(state_->steps_since_image);
      if (result_.grasp_attempts_by_step.size() <= t) {
        result_.grasp_attempts_by_step.resize(t + 1, 0);
        result_.grasp_successes_by_step.resize(t + 1, 0);
      }
      ++result_.grasp_attempts_by_step[t];
      result_.grasp_successes_by_step[t] += success ? 1 : 0;
      result_.picks += outcome.objects_moved_to_other_bin;
    } else {
      ++result_.shifts;
    }
    Step step;
    step.index = result_.actions++;
    step.choice = choice;
    step.outcome = outcome;
    const Observation before = std::move(*state_);
    step.before = &before;
    state_.reset();
    if (!limits_reached() || settings_.observe_after_last_action) {
      if (predictor_) state_ = predictor_->predict(before, choice, outcome);
      if (!state_) measure(before.bin);
    }
    step.after = state_ ? &*state_ : nullptr;
    if (observer_) observer_->on_step(step);
  }

  Robot& robot_;
  Policy& policy_;
  const LoopSettings& settings_;
  std::mt19937_64& rng_;
  LoopObserver* observer_;
  ObservationPredictor* predictor_;
  double start_s_;
  std::vector<int> bins_;
  std::size_t bin_slot_ = 0;
  int empty_bins_in_a_row_ = 0;
  int failed_grasps_in_a_row_ = 0;
  std::optional<Observation> state_;  // nothing: measure before the next decision
  LoopResult result_;
};

}  // namespace

LoopResult run_acting_loop(Robot& robot, Policy& policy, const LoopSettings& settings, std::mt19937_64& rng,
                           LoopObserver* observer, ObservationPredictor* predictor) {
  return ActingLoop(robot, policy, settings, rng, observer, predictor).run();
}

}  // namespace pickahead
