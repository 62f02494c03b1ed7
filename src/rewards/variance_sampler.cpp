// The variance image Sigma^2 resampled like M's input (VarianceSampler).
#include <stdexcept>
#include <string>

#include "reward_uncertainty_common.hpp"

namespace pickahead {

namespace reward_uncertainty {

VarianceSampler::VarianceSampler(const OrthographicImage& image, const std::vector<float>& variance,
                                 const ManipulationModelConfig& model)
    : shifted_(image.width(), image.height(), image.pixel_density(), image.depth_min_m(), image.depth_max_m(),
               image.camera()) {
  const std::size_t pixels = static_cast<std::size_t>(image.width()) * static_cast<std::size_t>(image.height());
  if (variance.size() != pixels) {
    throw std::invalid_argument("reward uncertainty: variance image has " + std::to_string(variance.size()) +
                                " values, the depth image " + std::to_string(image.width()) + " x " +
                                std::to_string(image.height()) + " = " + std::to_string(pixels));
  }
  int u_min = image.width(), u_max = -1, v_min = image.height(), v_max = -1;
  for (std::size_t k = 0; k < pixels; ++k) {
    const float value = variance[k];
    if (!(value >= 0.0f) || !std::isfinite(value)) {
      throw std::invalid_argument("reward uncertainty: variance of pixel (" + std::to_string(k % image.width()) +
                                  ", " + std::to_string(k / image.width()) + ") is " + std::to_string(value) +
                                  ", expected a finite value >= 0");
    }
    if (value > 0.0f) {
      peak_ = std::max(peak_, value);
      const int u = static_cast<int>(k % image.width());
      const int v = static_cast<int>(k / image.width());
      u_min = std::min(u_min, u);
      u_max = std::max(u_max, u);
      v_min = std::min(v_min, v);
      v_max = std::max(v_max, v);
    }
  }
  if (peak_ <= 0.0f) return;
  auto& values = shifted_.data();
  for (std::size_t k = 0; k < pixels; ++k) values[k] = 1.0f + variance[k] / peak_;
  const double range = model.depth_max_m - model.depth_min_m;
  scale_ = static_cast<float>(peak_ / (range * range));
  // Image-plane box of the non-zero pixels (their whole area).
  const ImagePoint a = image.point_of_pixel(u_min - 0.5, v_min - 0.5);
  const ImagePoint b = image.point_of_pixel(u_max + 0.5, v_max + 0.5);
  box_min_ = {std::min(a.x, b.x), std::min(a.y, b.y)};
  box_max_ = {std::max(a.x, b.x), std::max(a.y, b.y)};
}

}  // namespace reward_uncertainty

namespace {

using reward_uncertainty::VarianceSampler;

}  // namespace

std::vector<float> input_variance_window(const OrthographicImage& image, const std::vector<float>& variance,
                                         const WindowPose& pose, double side_m, int size_px,
                                         const ManipulationModelConfig& model) {
  return VarianceSampler(image, variance, model).window(pose, side_m, size_px);
}

}  // namespace pickahead
