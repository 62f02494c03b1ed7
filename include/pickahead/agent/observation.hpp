#pragma once
// What a policy sees: the depth image of one bin, measured by the camera or predicted by the transition
// model, with the cumulative pixel-wise variance Sigma^2 of the prediction (paper III-E, eq. 7).

#include <cstdint>
#include <vector>

#include "pickahead/image/orthographic_image.hpp"
#include "pickahead/robot/robot.hpp"

namespace pickahead {

enum class ImageSource : std::uint8_t { measured, predicted };

struct Observation {
  OrthographicImage image;         // depth (m from the camera), 0 = no measurement
  // Sigma^2 per pixel of `image`, m^2, row-major. Empty after a measurement (the sensor counts as
  // perfect, eq. 7: Sigma_0^2 = 0); a prediction fills it.
  std::vector<float> variance_m2;
  int bin = 0;                     // robot bin index the image shows
  BinGeometry bin_geometry;        // that bin in the world
  ImageSource source = ImageSource::measured;
  int steps_since_image = 0;       // t of the paper: actions since the last measured image (0: measured)
  int image_number = 0;            // ordinal of the last measured image in the run this state comes from

  static Observation measured(OrthographicImage image, int bin, const BinGeometry& geometry, int image_number = 0);

  bool is_measured() const { return source == ImageSource::measured; }
  bool is_predicted() const { return source == ImageSource::predicted; }
  // True when some pixel has a non-zero Sigma^2 (only then does an action's reward have a sigma_a).
  bool has_variance() const;
  double max_variance_m2() const;
};

}  // namespace pickahead
