#pragma once
// Predicted against true depth images, for the experiments that show and score predictions. Private to
// src/experiments.

#include <cmath>
#include <vector>

#include "pickahead/image/orthographic_image.hpp"

namespace pickahead {

// |a - b| shown red from this difference on in the pictures.
inline constexpr double difference_picture_max_m = 0.02;

// |a - b| per pixel in meters; 0 where either image has no measurement. Same geometry assumed.
inline std::vector<float> abs_depth_difference_m(const OrthographicImage& a, const OrthographicImage& b) {
  std::vector<float> difference(a.data().size(), 0.0f);
  for (std::size_t p = 0; p < difference.size(); ++p) {
    if (a.data()[p] > 0.0f && b.data()[p] > 0.0f) difference[p] = std::abs(a.data()[p] - b.data()[p]);
  }
  return difference;
}

// Mean |a - b| in mm over the pixels measured in both (0 when there are none).
inline double mean_abs_difference_mm(const OrthographicImage& a, const OrthographicImage& b) {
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

}  // namespace pickahead
