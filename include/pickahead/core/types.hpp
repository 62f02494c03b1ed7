#pragma once
// Small value types shared by every module. Units are SI: meters, radians, seconds.

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

namespace pickahead {

// A planar gripper pose in the world frame: position (x, y, z) in meters, yaw a about +z in radians.
// z is the height of the finger tips above the table plane.
struct Pose {
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;
  double a = 0.0;
};

// The six manipulation primitives of the paper (section III-A): four grasps with a pre-shaped finger
// opening, and two shifts with closed fingers along the gripper's +x or +y axis.
enum class Primitive : std::uint8_t {
  grasp_025 = 0,
  grasp_050 = 1,
  grasp_070 = 2,
  grasp_086 = 3,
  shift_x = 4,
  shift_y = 5,
};

inline constexpr int primitive_count = 6;
inline constexpr int grasp_primitive_count = 4;
// Pre-shaped finger opening of each grasp primitive, in meters (the full distance between the jaws).
inline constexpr std::array<double, grasp_primitive_count> grasp_opening_m = {0.025, 0.05, 0.07, 0.086};
// Distance a shift moves the closed fingers, in meters.
inline constexpr double shift_distance_m = 0.03;

constexpr bool is_grasp(Primitive p) { return static_cast<int>(p) < grasp_primitive_count; }
constexpr bool is_shift(Primitive p) { return !is_grasp(p); }
constexpr int index_of(Primitive p) { return static_cast<int>(p); }
// Throws std::invalid_argument naming the value when it is not in 0..5.
Primitive primitive_from_index(int index);
double pre_shaped_opening_m(Primitive grasp);
std::string_view to_string(Primitive p);
Primitive primitive_from_string(std::string_view name);

struct Action {
  Pose pose;
  Primitive primitive = Primitive::grasp_050;
  int bin = 0;  // index of the bin the action is meant for
};

// What the robot observed after executing an action.
struct Outcome {
  // Reward as the robot measures it: grasps 1 if an object is held after the lift, else 0. Shifts leave
  // it at 0; their reward needs the grasp network and is computed by the caller (see agent).
  double reward = 0.0;
  bool refused_collision = false;  // the fingers would hit a bin wall: not executed
  double final_opening_m = 0.0;    // finger opening after the lift (grasps) or at the end (shifts)
  // Picks: objects a held grasp carried off that have come to rest inside the other bin (over its inner
  // area, below its wall top). Ground truth from the simulation, 0 on a real robot.
  int objects_moved_to_other_bin = 0;
  int objects_lost = 0;                // objects that left the bins during the action (never picks)
  bool physics_reset = false;          // the simulation blew up and was restored to before the action
  double robot_time_s = 0.0;           // robot time this action cost
};

std::string describe(const Pose& pose);

}  // namespace pickahead
