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
  double object_friction = 0.9;  // object against object
  // Object against the bin's floor and walls (the bin's own, whatever the object's): wood on
  // polypropylene. Lower than the fingers', so that closed fingers pressing on a cube's top drag it.
  double bin_friction = 0.35;
  // Finger against object (the fingers' own, whatever the object's): plastic finger tips on wood. With
  // the rounded tips, fingers closing 2 mm below a cube's top edge press on the rounding at about 37
  // degrees, steeper than this friction holds (tan 37° = 0.75), and slip off; at 1.2 they held it there.
  double finger_friction = 0.6;
  // A step after which an object moves or turns faster than this counts as a blow-up: the action is
  // undone. Thin rods of falling novel piles spin about their own axes numerically, with the stiff
  // contacts above 200 rad/s (novel, seed 3); real blow-ups go far beyond 1000.
  double max_object_speed_m_per_s = 20.0;
  double max_object_angular_speed_rad_per_s = 1000.0;
  // Contacts of objects, floor and walls (MuJoCo's solref and solimp): stiff enough that nothing sinks.
  // MuJoCo's default time constant (0.02 s) let a finger press a 10 g cube 7 mm into the floor, and piles
  // rest 1-3 mm deep in each other; a wooden block on a plastic bin floor gives no measurable amount.
  // The time constant is twice the time step, the smallest MuJoCo integrates stably; a harder impedance
  // (0.99-0.999) made falling piles jitter out of the bin (docs/simulation.md).
  double contact_time_constant_s = 0.004;
  double contact_damping_ratio = 1.0;
  double contact_impedance_min = 0.9;    // solimp (MuJoCo's): the impedance at zero penetration ...
  double contact_impedance_max = 0.95;   // ... rising to this ...
  double contact_impedance_width_m = 0.001;  // ... over this penetration
  // Motions as the original makes them on the Franka (../shared/DESIGN.md, "Motions of the original"):
  // every approach down is guarded, stopping on the contact force on the gripper; the computed z is a
  // floor it never passes. It starts approach_clearance_m above the highest point under the fingers
  // (the rest of the way down is free space, so starting higher would change nothing but the wall time)
  // and descends at descend_speed_m_per_s, slowly enough that the force overshoots by little.
  double approach_clearance_m = 0.01;
  double descend_speed_m_per_s = 0.05;
  double grasp_stop_force_n = 7.0;     // a grasp's descent stops above this upward force
  double shift_stop_force_n = 6.0;     // a shift's descent
  double shift_side_stop_force_n = 10.0;  // a shift's sideways motion stops above this force in x/y
  double shift_speed_m_per_s = 0.1;    // sideways (the original: 10 % of the arm's limits)
  // The fingers close (and open) at this speed of the opening, as a Franka Hand does (each finger at
  // 5 cm/s), each until it presses with grasp_force_n; a grasp holds when the opening after the lift is above
  // grasp_detect_opening_m (the original's check: the hand holds, wider than 5 mm).
  double finger_speed_m_per_s = 0.1;
  double grasp_force_n = 20.0;
  double grasp_detect_opening_m = 0.005;
  // The lift and the carry, which move held objects, follow a minimum-jerk profile (no velocity or
  // acceleration step at either end) at most this fast and accelerating at most this much. 3 m/s²
  // carries 0.22 m in 0.65 s, still quicker than the robot-time model's 6.5 s grasp allows for; at the
  // Panda's Cartesian limit (13) the second cube of a two-cube grasp came loose and left the bins.
  // Simulated speeds are shortened against the real robot to keep wall time low; the robot-time model,
  // not the simulated time, gives the time a real robot would need.
  double lift_speed_m_per_s = 1.5;
  double carry_speed_m_per_s = 2.5;
  double held_acceleration_m_per_s2 = 3.0;
  // The fingers open over the other bin once the gripper and what it holds move slower than this (for
  // at most release_wait_max_s): an object let go at speed flies out of the bin.
  double release_speed_m_per_s = 0.02;
  double release_clearance_m = 0.01;  // lowered to this far above what lies below before it opens
  double release_wait_max_s = 0.5;
  double lift_height_m = 0.13;          // finger tip height after the lift (above the bin walls)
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
