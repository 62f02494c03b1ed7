#pragma once
// Motion constants that SimRobot's world keeping (sim_robot.cpp) and its actions (actions.cpp) share
// (internal to the sim module).

namespace pickahead::sim {

constexpr double park_x_m = 0.0, park_y_m = 0.6, park_z_m = 0.3;  // out of every camera view
constexpr double resting_check_s = 0.04;  // after the lift: objects slow at both ends of this pause sleep

}  // namespace pickahead::sim
