#pragma once
// Helpers shared by the simulation tests: controlled scenes and actions computed like the agent does.

#include <cmath>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "pickahead/robot/action_height.hpp"
#include "pickahead/robot/gripper.hpp"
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

// A config whose scene is a random pile of `count` objects of `set` in bin 0.
inline SimConfig pile_config(const std::string& set, int count, std::uint64_t seed) {
  SimConfig config;
  config.scene.object_set = set;
  config.scene.object_count = count;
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

// A grasp at the centre and yaw of the highest object in `bin` whose fingers clear the walls, if any.
inline std::optional<Action> grasp_highest_object(SimRobot& robot, int bin, Primitive primitive) {
  const BinGeometry b = robot.bin(bin);
  std::optional<Action> best;
  double best_z = -1.0;
  for (const auto& o : robot.objects()) {
    if (o.bin != bin || o.z <= best_z) continue;
    const Action action = action_at(robot, bin, o.x, o.y, o.yaw, primitive);
    if (fingers_hit_wall(action, b)) continue;
    best = action;
    best_z = o.z;
  }
  return best;
}

inline double distance_xy(const ObjectState& a, const ObjectState& b) { return std::hypot(a.x - b.x, a.y - b.y); }

inline std::string describe(const ObjectState& s) {
  return s.family + " at (" + std::to_string(s.x) + ", " + std::to_string(s.y) + ", " + std::to_string(s.z) +
         ") yaw " + std::to_string(s.yaw) + " bin " + std::to_string(s.bin);
}

}  // namespace pickahead::sim::testing
