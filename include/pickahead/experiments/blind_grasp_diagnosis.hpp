#pragma once
// Why grasps on predicted states fail: an observer of the acting loop that judges every blind grasp (one
// chosen on a predicted state) against the truth, which a simulated robot can show without robot time
// (Robot::ground_truth_image). For each it records M's reward psi of the chosen grasp on the prediction
// and on the truth; for the failed ones it draws the predicted state next to the truth with M's psi on
// both. A failure whose grasp M also rates high on the truth is M's (or the physics'); one that M rates
// low on the truth was caused by the prediction. LibTorch-free header.

#include <optional>
#include <vector>

#include <nlohmann/json.hpp>

#include "pickahead/agent/acting_loop.hpp"
#include "pickahead/agent/learned_policy.hpp"
#include "pickahead/image/rgb_image.hpp"

namespace pickahead {

struct BlindGrasp {
  int step = 0;               // executed actions before it in the run
  int steps_since_image = 0;  // t
  Action action;
  bool success = false;
  double psi_predicted = 0.0;  // M's reward of the chosen grasp on the predicted state
  double sigma_a = 0.0;        // its uncertainty from Sigma^2
  double psi_truth = 0.0;      // M's reward of the same grasp (same map cell) on the true state
  double l1_mm = 0.0;          // mean |predicted - true| depth over pixels valid in both (mm)
  nlohmann::json to_json() const;
};

// psi above this on the truth: the grasp was a good choice on the true state too.
inline constexpr double good_grasp_psi = 0.5;

class BlindGraspDiagnosis final : public LoopObserver {
 public:
  // `policy` is the loop's policy (its last maps are those of the state each step was chosen on).
  // At most `max_pictures` failures are drawn (all are recorded).
  BlindGraspDiagnosis(Robot& robot, const LearnedPolicy& policy, int max_pictures = 12);
  void on_image(const Observation& measured) override;
  void on_step(const Step& step) override;

  const std::vector<BlindGrasp>& blind_grasps() const { return grasps_; }
  // One row per drawn failure: predicted | true | |difference| 0-20 mm | psi predicted | psi true, the
  // chosen grasp marked white; psi at the chosen rotation, the best grasp primitive per cell, 0-1 blue-red.
  RgbImage picture() const;
  // Counts: blind grasps, failures, failures with psi_truth >= good_grasp_psi, and every grasp.
  nlohmann::json to_json() const;

 private:
  Robot& robot_;
  const LearnedPolicy& policy_;
  int max_pictures_;
  std::optional<OrthographicImage> truth_;  // of the state the next action is chosen on
  std::vector<BlindGrasp> grasps_;
  std::vector<RgbImage> rows_;
};

}  // namespace pickahead
