// SimRobot's camera: the orthographic depth image of a bin (with the stereo sensor model) and its colour
// picture.
#include "pickahead/sim/sim_robot.hpp"

#include <algorithm>
#include <cmath>

#include "depth_renderer.hpp"
#include "sim_world.hpp"

namespace pickahead::sim {

OrthographicImage SimRobot::camera_geometry(int bin_index) const {
  const BinGeometry b = bin(bin_index);
  const auto& c = config_.camera;
  const int width = static_cast<int>(std::lround((b.inner_size_x_m + 2 * c.margin_m) * c.pixel_density_px_per_m));
  const int height = static_cast<int>(std::lround((b.inner_size_y_m + 2 * c.margin_m) * c.pixel_density_px_per_m));
  return OrthographicImage(width, height, c.pixel_density_px_per_m, c.depth_min_m, c.depth_max_m,
                           {b.center_x_m, b.center_y_m, c.height_above_floor_m, 0.0});
}

OrthographicImage SimRobot::render_depth(int bin_index, bool sensor_model) {
  const auto& c = config_.camera;
  auto& w = *world_;
  OrthographicImage image = render_view(w.model, w.data, camera_geometry(bin_index), w.camera_groups).depth;
  const int width = image.width(), height = image.height();
  if (sensor_model) {
    // Stereo cameras lose pixels at steep depth edges and add noise elsewhere.
    std::normal_distribution<float> noise(0.0f, static_cast<float>(c.depth_noise_m));
    std::bernoulli_distribution missing(c.edge_missing_probability);
    const auto clean = image.data();
    for (int v = 0; v < height; ++v) {
      for (int u = 0; u < width; ++u) {
        const float d = clean[static_cast<std::size_t>(v) * width + u];
        float jump = 0.0f;
        if (u > 0) jump = std::max(jump, std::abs(d - clean[static_cast<std::size_t>(v) * width + u - 1]));
        if (u + 1 < width) jump = std::max(jump, std::abs(d - clean[static_cast<std::size_t>(v) * width + u + 1]));
        if (v > 0) jump = std::max(jump, std::abs(d - clean[static_cast<std::size_t>(v - 1) * width + u]));
        if (v + 1 < height) jump = std::max(jump, std::abs(d - clean[static_cast<std::size_t>(v + 1) * width + u]));
        float& out = image.at(u, v);
        out = (jump > c.edge_threshold_m && missing(rng_)) ? 0.0f : d + noise(rng_);
      }
    }
  }
  // Outside the camera's range there is no measurement.
  for (float& d : image.data()) {
    if (d != 0.0f && (d < c.depth_min_m || d > c.depth_max_m)) d = 0.0f;
  }
  return image;
}

OrthographicImage SimRobot::take_image(int bin_index) {
  if (!settled_by_last_action_) settle();
  settled_by_last_action_ = false;
  robot_time_s_ += config_.time.image_s;
  return render_depth(bin_index, config_.camera.sensor_model);
}

RgbImage SimRobot::take_color_image(int bin_index) {
  auto& w = *world_;
  return shade(w.model, render_view(w.model, w.data, camera_geometry(bin_index), w.camera_groups));
}

}  // namespace pickahead::sim
