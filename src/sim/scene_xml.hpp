#pragma once
// MJCF text of the scene: table plane, bins, objects with free joints, and the floating gripper.

#include <string>
#include <vector>

#include "pickahead/robot/gripper.hpp"
#include "pickahead/sim/object_sets.hpp"
#include "pickahead/sim/sim_config.hpp"

namespace pickahead::sim {

// Geom groups: what the camera sees and what it does not.
inline constexpr int group_static = 0;   // table plane and bin walls
inline constexpr int group_objects = 1;
inline constexpr int group_gripper = 3;  // excluded from the depth image

// Masses of the simulated gripper; its shape is pickahead::GripperGeometry.
inline constexpr double palm_mass_kg = 0.6;
inline constexpr double finger_mass_kg = 0.05;
// Finger servos: stiff enough that a finger follows its ramped target within a fraction of a mm and
// saturates at PhysicsConfig::grasp_force_n once blocked 5 mm short of it; damped to about 0.6 of
// critical (with the finger's mass).
// The finger tips are rounded across the finger's width (the radius of its half thickness).
inline constexpr double finger_tip_radius_m = GripperGeometry::finger_half_thickness_m;
inline constexpr double finger_servo_gain_n_per_m = 4000.0;
inline constexpr double finger_damping_n_s_per_m = 17.0;

std::vector<BinGeometry> bin_layout(const SceneConfig& scene);
// Bodies of the scene with `object_count` objects, the world body included.
int scene_body_count(std::size_t object_count);
// Object bodies are named "object<i>", gripper joints gx, gy, gz, ga, finger joints fl, fr.
std::string scene_xml(const SimConfig& config, const std::vector<ObjectSpec>& objects);

}  // namespace pickahead::sim
