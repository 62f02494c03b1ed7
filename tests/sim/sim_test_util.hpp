#pragma once
// Helpers shared by the simulation tests: controlled scenes and actions computed like the agent does.

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "pickahead/robot/action_height.hpp"
#include "pickahead/sim/sim_robot.hpp"

namespace pickahead::sim::testing {

inline constexpr double cube_size_m = 0.025;
inline constexpr double floor_depth_m = 0.35;  // camera height above the floor (default config)

// A config without the random pile, for scenes built with place_objects.
inline SimConfig empty_scene_config(std::uint64_t seed = 1) {
  SimConfig config;
  config.scene.object_count = 0;
  config.seed = seed;
  return config;
}

// An action at (x, y, a) with its height from a ground-truth depth image of the bin, as the agent does.
inline Action action_at(SimRobot& robot, int bin, double x, double y, double a, Primitive primitive) {
  const OrthographicImage image = robot.render_depth(bin, false);
  Action action;
  action.bin = bin;
  action.primitive = primitive;
  action.pose = {x, y, action_height(image, x, y, a, primitive), a};
  return action;
}

inline double distance_xy(const ObjectState& a, const ObjectState& b) { return std::hypot(a.x - b.x, a.y - b.y); }

inline std::string describe(const ObjectState& s) {
  return s.family + " at (" + std::to_string(s.x) + ", " + std::to_string(s.y) + ", " + std::to_string(s.z) +
         ") yaw " + std::to_string(s.yaw) + " bin " + std::to_string(s.bin);
}

}  // namespace pickahead::sim::testing
