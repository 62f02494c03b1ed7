#pragma once
// MJCF text of the scene: table plane, bins, objects with free joints, and the floating gripper.

#include <string>
#include <vector>

#include "pickahead/sim/object_sets.hpp"
#include "pickahead/sim/sim_config.hpp"

namespace pickahead::sim {

// Geom groups: what the camera sees and what it does not.
inline constexpr int group_static = 0;   // table plane and bin walls
inline constexpr int group_objects = 1;
inline constexpr int group_gripper = 3;  // excluded from the depth image

// Gripper geometry (meters), like the Franka Hand.
struct GripperGeometry {
  static constexpr double finger_half_thickness_m = 0.005;  // along the closing direction (gripper x)
  static constexpr double finger_half_width_m = 0.01;       // along gripper y
  static constexpr double finger_half_length_m = 0.05;      // 10 cm fingers keep the palm above the walls
  static constexpr double max_opening_m = 0.086;
  static constexpr double palm_mass_kg = 0.6;
  static constexpr double finger_mass_kg = 0.05;
};

std::vector<BinGeometry> bin_layout(const SceneConfig& scene);
// Object bodies are named "object<i>", gripper joints gx, gy, gz, ga, finger joints fl, fr.
std::string scene_xml(const SimConfig& config, const std::vector<ObjectSpec>& objects);

}  // namespace pickahead::sim
