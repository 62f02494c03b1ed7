#pragma once
// The picture grid of the paper's Fig. 5: one row per example, columns
//   before | true after | for each predictor: prediction | uncertainty (sigma)
// Depth is grey with one depth range for the whole grid (nearer brighter, no measurement black); sigma is
// blue (0) to red (sigma_max) with one scale for the whole grid, so pictures compare across rows.

#include <optional>
#include <string>
#include <vector>

#include "pickahead/image/rgb_image.hpp"

namespace pickahead {

struct PredictorOutput {
  std::vector<float> prediction_m;  // n x n depths in meters, 0 = no measurement
  std::vector<float> variance_m2;   // per-pixel variance in m^2, or empty: the predictor gives none
};

struct TransitionGridExample {
  std::vector<float> before_m;            // n x n window before the action
  std::vector<float> true_after_m;        // the same window after it
  std::vector<PredictorOutput> outputs;   // one per predictor, in the order of the predictor names
};

struct TransitionGridOptions {
  int upscale = 2;  // each window pixel becomes upscale x upscale picture pixels
  int gap_px = 2;   // white gap between pictures and between rows
  // Depth range of the grey scale; by default that of the valid depths of all before and true after
  // windows (predictions outside it clamp), with the deepest mapped to dark grey (not black) so that
  // the floor stays distinct from "no measurement".
  std::optional<double> depth_min_m, depth_max_m;
  // Sigma shown as red; by default the largest sigma in the grid. Sigma is sqrt(variance), no floor.
  std::optional<double> sigma_max_m;
};

struct TransitionGrid {
  RgbImage image;
  // Column labels left to right, for a caption: "before", "true after", then "<name> prediction" and,
  // for predictors that give a variance in at least one example, "<name> sigma". Examples without a
  // variance for such a predictor show its sigma picture black.
  std::vector<std::string> column_labels;
};

// Throws std::invalid_argument naming the example and field when there are no examples, a window is not
// square, windows differ in size, an example has not one output per predictor name, a variance does not
// match its window, or the options are out of range (upscale < 1, gap < 0, depth_min >= depth_max,
// sigma_max < 0).
TransitionGrid transition_grid(const std::vector<TransitionGridExample>& examples,
                               const std::vector<std::string>& predictor_names,
                               const TransitionGridOptions& options = {});

}  // namespace pickahead
