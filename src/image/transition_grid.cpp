#include "pickahead/image/transition_grid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "pickahead/image/colormap.hpp"
#include "pickahead/image/orthographic_image.hpp"

namespace pickahead {

namespace {

// With the automatic range the deepest depth sits this fraction of the span above the range's far end,
// so it comes out dark grey instead of nearly black.
constexpr double floor_margin_fraction = 0.25;
// Window pictures have no metric use here; the density only satisfies OrthographicImage.
constexpr double picture_pixel_density_px_per_m = 500.0;

void check_window(const std::vector<float>& window, std::size_t expected, std::size_t example, const std::string& field) {
  if (window.size() != expected) {
    throw std::invalid_argument("transition_grid: example " + std::to_string(example) + " " + field + " has " +
                                std::to_string(window.size()) + " values, expected " + std::to_string(expected));
  }
}

}  // namespace

TransitionGrid transition_grid(const std::vector<TransitionGridExample>& examples,
                               const std::vector<std::string>& predictor_names, const TransitionGridOptions& options) {
  if (examples.empty()) throw std::invalid_argument("transition_grid: no examples");
  if (options.upscale < 1) {
    throw std::invalid_argument("transition_grid: upscale must be >= 1, got " + std::to_string(options.upscale));
  }
  if (options.gap_px < 0) {
    throw std::invalid_argument("transition_grid: gap_px must be >= 0, got " + std::to_string(options.gap_px));
  }
  const std::size_t pixels = examples.front().before_m.size();
  const auto side = static_cast<int>(std::llround(std::sqrt(static_cast<double>(pixels))));
  if (pixels == 0 || static_cast<std::size_t>(side) * static_cast<std::size_t>(side) != pixels) {
    throw std::invalid_argument("transition_grid: example 0 before has " + std::to_string(pixels) +
                                " values, not an n x n window");
  }

  // Validate, collect the depth and sigma ranges, and see which predictors give a variance.
  double nearest_m = std::numeric_limits<double>::infinity(), deepest_m = 0.0, largest_sigma_m = 0.0;
  std::vector<bool> has_variance(predictor_names.size(), false);
  const auto widen = [&](const std::vector<float>& window) {
    for (const float depth : window) {
      if (depth <= 0.0f) continue;
      nearest_m = std::min(nearest_m, static_cast<double>(depth));
      deepest_m = std::max(deepest_m, static_cast<double>(depth));
    }
  };
  for (std::size_t e = 0; e < examples.size(); ++e) {
    const TransitionGridExample& example = examples[e];
    check_window(example.before_m, pixels, e, "before");
    check_window(example.true_after_m, pixels, e, "true after");
    if (example.outputs.size() != predictor_names.size()) {
      throw std::invalid_argument("transition_grid: example " + std::to_string(e) + " has " +
                                  std::to_string(example.outputs.size()) + " predictor outputs, expected " +
                                  std::to_string(predictor_names.size()) + " (one per predictor name)");
    }
    widen(example.before_m);
    widen(example.true_after_m);
    for (std::size_t m = 0; m < predictor_names.size(); ++m) {
      const PredictorOutput& output = example.outputs[m];
      // Predictions do not widen the range: one wild pixel would wash out every picture; they clamp.
      check_window(output.prediction_m, pixels, e, predictor_names[m] + " prediction");
      if (output.variance_m2.empty()) continue;
      check_window(output.variance_m2, pixels, e, predictor_names[m] + " variance");
      has_variance[m] = true;
      for (const float variance : output.variance_m2) {
        if (variance > 0.0f) largest_sigma_m = std::max(largest_sigma_m, std::sqrt(static_cast<double>(variance)));
      }
    }
  }

  if (!std::isfinite(nearest_m)) nearest_m = deepest_m = 0.0;  // nothing measured: any range will do
  const double span_m = std::max(deepest_m - nearest_m, 1e-3);
  const double depth_min_m = options.depth_min_m.value_or(nearest_m);
  const double depth_max_m = options.depth_max_m.value_or(deepest_m + floor_margin_fraction * span_m);
  if (!(depth_min_m < depth_max_m)) {
    throw std::invalid_argument("transition_grid: depth_min_m (" + std::to_string(depth_min_m) +
                                ") must be < depth_max_m (" + std::to_string(depth_max_m) + ")");
  }
  const double sigma_max_m = options.sigma_max_m.value_or(largest_sigma_m);
  if (!(sigma_max_m >= 0.0)) {
    throw std::invalid_argument("transition_grid: sigma_max_m must be >= 0, got " + std::to_string(sigma_max_m));
  }

  OrthographicImage depth_picture(side, side, picture_pixel_density_px_per_m, depth_min_m, depth_max_m);
  const auto grey = [&](const std::vector<float>& window) {
    depth_picture.data() = window;
    return upscale_nearest(depth_to_grey(depth_picture), options.upscale);
  };
  const auto sigma_picture = [&](const std::vector<float>& variance) {
    std::vector<float> sigma(pixels, std::numeric_limits<float>::quiet_NaN());  // NaN: black, no variance
    for (std::size_t k = 0; k < variance.size(); ++k) sigma[k] = std::sqrt(std::max(variance[k], 0.0f));
    return upscale_nearest(colorize(sigma, side, side, 0.0, sigma_max_m), options.upscale);
  };

  TransitionGrid grid;
  grid.column_labels = {"before", "true after"};
  for (std::size_t m = 0; m < predictor_names.size(); ++m) {
    grid.column_labels.push_back(predictor_names[m] + " prediction");
    if (has_variance[m]) grid.column_labels.push_back(predictor_names[m] + " sigma");
  }

  std::vector<RgbImage> rows;
  rows.reserve(examples.size());
  for (const TransitionGridExample& example : examples) {
    std::vector<RgbImage> columns = {grey(example.before_m), grey(example.true_after_m)};
    for (std::size_t m = 0; m < predictor_names.size(); ++m) {
      columns.push_back(grey(example.outputs[m].prediction_m));
      if (has_variance[m]) columns.push_back(sigma_picture(example.outputs[m].variance_m2));
    }
    rows.push_back(hconcat(columns, options.gap_px));
  }
  grid.image = vconcat(rows, options.gap_px);
  return grid;
}

}  // namespace pickahead
