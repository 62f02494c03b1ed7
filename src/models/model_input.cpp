#include "pickahead/models/model_input.hpp"

namespace pickahead {

WindowPose action_window_pose(const OrthographicImage& image, const Pose& pose) {
  return {image.world_to_image(pose.x, pose.y), pose.a - image.camera().a};
}

std::vector<float> action_window(const OrthographicImage& image, const Pose& pose, const ManipulationModelConfig& config,
                                 float outside_depth_m) {
  std::vector<float> window =
      crop_window(image, action_window_pose(image, pose), config.window_side_m, manipulation_window_px, outside_depth_m);
  normalize_depths(window, config);
  return window;
}

}  // namespace pickahead
