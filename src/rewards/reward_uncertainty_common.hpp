#pragma once
// What the exact sigma_a (reward_uncertainty.cpp), the estimator and the shortcut (reward_variance_maps.cpp)
// share: the resampling of Sigma^2 into M's input, eval mode for autograd and the cell check. Internal to
// src/rewards (includes LibTorch).

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "pickahead/models/manipulation_model.hpp"
#include "pickahead/rewards/reward_uncertainty.hpp"

namespace pickahead::reward_uncertainty {

// Throws std::invalid_argument when the cell is outside the maps of `g`.
void check_cell(const RewardMapGeometry& g, const MapIndex& c);

// Eval-mode semantics for autograd passes through forward(); restores the module's mode.
class EvalMode {
 public:
  explicit EvalMode(ManipulationModel& module) : module_(module), was_training_(module->is_training()) {
    module_->eval();
  }
  ~EvalMode() { module_->train(was_training_); }
  EvalMode(const EvalMode&) = delete;
  EvalMode& operator=(const EvalMode&) = delete;

 private:
  ManipulationModel& module_;
  bool was_training_;
};

// Resamples the variance image like crop_window resamples depth, but as a true area mean: crop_window
// skips zeros as "no measurement", and a variance of 0 is a value. So it samples 1 + Sigma^2 / peak
// (never 0; 1 outside the image) and subtracts the 1 again: exact for zero-variance pixels, float
// rounding of about 1e-7 of the peak variance elsewhere.
class VarianceSampler {
 public:
  VarianceSampler(const OrthographicImage& image, const std::vector<float>& variance,
                  const ManipulationModelConfig& model);

  bool empty() const { return peak_ <= 0.0f; }
  const ImagePoint& box_min() const { return box_min_; }
  const ImagePoint& box_max() const { return box_max_; }

  // False only when the square footprint cannot reach a non-zero pixel (a cheap circle test).
  bool may_touch(const WindowPose& pose, double side_m) const {
    if (empty()) return false;
    const double dx = std::max({box_min_.x - pose.center.x, 0.0, pose.center.x - box_max_.x});
    const double dy = std::max({box_min_.y - pose.center.y, 0.0, pose.center.y - box_max_.y});
    const double reach = side_m * std::numbers::sqrt2 / 2.0 + 2.0 / shifted_.pixel_density();
    return dx * dx + dy * dy <= reach * reach;
  }

  // Canvas-pixel variance of the model input, normalised units^2.
  std::vector<float> window(const WindowPose& pose, double side_m, int size_px) const {
    if (empty()) return std::vector<float>(static_cast<std::size_t>(size_px) * size_px, 0.0f);
    std::vector<float> w = crop_window(shifted_, pose, side_m, size_px, 1.0f);
    for (float& value : w) value = std::max(0.0f, value - 1.0f) * scale_;
    return w;
  }

 private:
  OrthographicImage shifted_;
  float peak_ = 0.0f;
  float scale_ = 0.0f;
  ImagePoint box_min_;
  ImagePoint box_max_;
};

}  // namespace pickahead::reward_uncertainty
