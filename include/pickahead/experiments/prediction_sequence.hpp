#pragma once
// Several actions ahead from one image (paper III-E, Fig. 1 and 6): the acting loop with the learned
// policy choosing by the lower confidence bound on the predicted image, the transition model predicting
// its result (conditioned on M's estimated reward) and adding its variance to Sigma^2, and so on, without
// a new image. The actions are executed on the robot, which also takes the true image after each one, so
// every predicted image has a true image to compare with. LibTorch-free header.

#include <cstdint>
#include <vector>

#include <nlohmann/json.hpp>

#include "pickahead/agent/learned_policy.hpp"
#include "pickahead/prediction/transition_predictor.hpp"
#include "pickahead/image/rgb_image.hpp"
#include "pickahead/robot/robot.hpp"

namespace pickahead {

struct PredictionSequenceConfig {
  int steps = 4;             // actions after the one image
  int bin = 0;
  int samples = 20;          // N of eq. 5
  std::uint64_t seed = 0;
  LearnedPolicyConfig policy;  // greedy `single` by default (lower confidence bound with its lcb_alpha)
};

struct PredictionStep {
  Action action;
  double estimated_reward = 0.0;  // psi of the chosen action on the predicted image
  double sigma_a = 0.0;           // its uncertainty (eq. 6, exact) from Sigma^2 before the action
  int steps_since_image = 0;      // t of the state the action was chosen on (0: measured)
  double true_reward = 0.0;       // what the robot measured executing it
  double max_sigma_m = 0.0;       // max over the image of sqrt(Sigma^2) after the prediction
  double l1_mm = 0.0;             // mean |predicted - true| over pixels measured in both, after the action
  double l1_mm_nothing_changes = 0.0;  // the same for the image taken before the sequence
  OrthographicImage predicted;    // after the action
  OrthographicImage truth;        // taken by the robot after the action
  std::vector<float> variance_m2; // Sigma^2 after the action
};

struct PredictionSequence {
  OrthographicImage measured;  // the one image at t = 0
  // Fewer than config.steps when the bin was found empty. When the policy found no action on a predicted
  // state the loop took a new image: the steps after it have a smaller steps_since_image.
  std::vector<PredictionStep> steps;

  nlohmann::json to_json() const;
  // One row per step: true image | predicted image | |error| (0-20 mm) | sigma (blue-red, 0-max).
  RgbImage picture() const;
};

// Runs the sequence on `robot` (its scene changes: the actions are executed).
PredictionSequence predict_sequence(Robot& robot, const ManipulationModelHandle& manipulation,
                                    const TransitionModelHandle& transition, const PredictionSequenceConfig& config);

}  // namespace pickahead
