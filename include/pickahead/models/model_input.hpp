#pragma once
// The input window of the manipulation model M for an action, shared by training (windows around the
// executed actions) and inference (rewards/reward_maps.hpp crops the same windows fully convolutionally).
// LibTorch-free.

#include <vector>

#include "pickahead/core/types.hpp"
#include "pickahead/image/orthographic_image.hpp"
#include "pickahead/models/manipulation_config.hpp"

namespace pickahead {

// The crop pose of a gripper at world pose (x, y, yaw a): centred at (x, y) in the image plane, window x
// axis along the gripper x axis, i.e. angle a - camera yaw from the image x axis.
WindowPose action_window_pose(const OrthographicImage& image, const Pose& pose);

// M's input for that gripper pose: the config's window (window_side_m, 32 x 32 px) cut out with
// crop_window, normalised with normalize_depths. outside_depth_m as in crop_window.
std::vector<float> action_window(const OrthographicImage& image, const Pose& pose, const ManipulationModelConfig& config,
                                 float outside_depth_m = 0.0f);

}  // namespace pickahead
