#pragma once
// Configuration of the simulated world. Defaults here are the defaults everywhere (docs/config.md).

#include <cstdint>
#include <string>
#include <string_view>

#include "pickahead/core/config_schema.hpp"
#include "pickahead/robot/robot.hpp"

namespace pickahead::sim {

enum class ObjectSet { blocks, mixed, novel };
const NamedValues<ObjectSet>& object_set_names();
ObjectSet object_set_from_string(const std::string& name);  // throws ConfigError naming the value
std::string to_string(ObjectSet set);
// The arranged scene of the paper's IV-D (arranged_scenes.hpp), named in place of an object set.
inline constexpr std::string_view row3_scene_name = "row3";

struct SceneConfig {
  std::string object_set = "blocks";  // or an arranged scene: row3_scene_name
  int object_count = 40;      // dropped into bin 0 at reset; ignored by an arranged scene
  int bin_count = 2;
  // The bin's size: BinGeometry's defaults (robot.hpp), the one place they are defined.
  double bin_inner_size_x_m = BinGeometry{}.inner_size_x_m;
  double bin_inner_size_y_m = BinGeometry{}.inner_size_y_m;
  double bin_wall_height_m = BinGeometry{}.wall_height_m;
  double bin_wall_thickness_m = BinGeometry{}.wall_thickness_m;
  double bin_gap_m = 0.03;  // free space between the outer walls of neighbouring bins (along x)
  // At most this fraction of a bin's inner volume may be taken by the objects' bounding boxes.
  double max_fill_fraction = 0.5;

  static const ConfigSchema<SceneConfig>& schema();
};

struct CameraConfig {
  double height_above_floor_m = 0.35;
  double depth_min_m = 0.22;
  double depth_max_m = 0.41;
  double pixel_density_px_per_m = 1000.0;
  double margin_m = 0.012;  // beyond the bin's inner area on each side (shows the wall tops)
  // Sensor model of a stereo camera: Gaussian depth noise and missing pixels at steep depth edges.
  bool sensor_model = false;
  double depth_noise_m = 0.0008;
  double edge_threshold_m = 0.008;      // neighbour depth jump that counts as a steep edge
  double edge_missing_probability = 0.5;

  static const ConfigSchema<CameraConfig>& schema();
};

struct PhysicsConfig {
  double timestep_s = 0.002;
  // Elliptic cones: with pyramidal ones (about half the cost per step) the heuristic's grasps in a
  // pile of 40 cubes slipped far more often (grasp rate 62 % vs 87 %, 10 seeds each). impratio 3
  // instead of 10: a grasp-and-place took 73 instead of 80 ms (bench, idle machine), the heuristic's
  // blocks grasp rate 95 +- 2 % instead of 89 +- 4 % (10 seeds each).
  std::string cone = "elliptic";
  double impratio = 3.0;
  std::string solver = "Newton";
  int solver_iterations = 30;
  double solver_tolerance = 1e-5;
  double object_friction = 0.9;
  double finger_friction = 1.2;
  // A step after which an object moves or turns faster than this counts as a blow-up: the action is
  // undone. (A thin rod in a novel scene once spun about its own axis at 207 rad/s, numerically.)
  double max_object_speed_m_per_s = 20.0;
  double max_object_angular_speed_rad_per_s = 200.0;
  // Simulated motion speeds: shortened against the real robot to keep wall time low; the robot-time
  // model, not the simulated time, gives the time a real robot would need.
  double descend_speed_m_per_s = 0.8;
  double lift_speed_m_per_s = 1.5;
  double carry_speed_m_per_s = 2.5;
  // The lift and the carry, which move held objects, follow a minimum-jerk profile (no velocity or
  // acceleration step at either end) at most this fast and accelerating at most this much. 3 m/s²
  // carries 0.22 m in 0.65 s, still quicker than the robot-time model's 6.5 s grasp allows for; at the
  // Panda's Cartesian limit (13) the second cube of a two-cube grasp came loose and left the bins.
  double held_acceleration_m_per_s2 = 3.0;
  double shift_speed_m_per_s = 0.4;
  double approach_clearance_m = 0.02;   // start the descent this far above the grasp height
  double lift_height_m = 0.13;          // finger tip height after the lift (above the bin walls)
  double grasp_detect_opening_m = 0.004;  // opening after the lift above which an object is held
  double settle_speed_m_per_s = 0.01;   // piles count as settled below this object speed
  double settle_max_s = 1.0;
  // Objects at rest farther than this from the action (and from a grasp's drop point) sleep until
  // something moving touches them: a pile far from the gripper costs no simulation time.
  double awake_radius_m = 0.06;

  static const ConfigSchema<PhysicsConfig>& schema();
};

struct SimConfig {
  SceneConfig scene;
  CameraConfig camera;
  PhysicsConfig physics;
  RobotTimeModel time;
  std::uint64_t seed = 0;

  // Reads a JSON object; absent fields keep their defaults, unknown or bad fields throw ConfigError
  // naming the field.
  static SimConfig from_json(const nlohmann::json& json);
  nlohmann::json to_json() const;
  static const ConfigSchema<SimConfig>& schema();  // every field with its JSON name, range and comment
  // The rules across fields (depth range, lift height over the walls, names of cone, solver, object set).
  void validate() const;
};

}  // namespace pickahead::sim
