#pragma once
// Simulated robots for the commands and experiments that need a fresh scene per seed.

#include "pickahead/robot/robot.hpp"
#include "pickahead/sim/sim_config.hpp"

namespace pickahead::sim {

// make(seed): a SimRobot of `config` with config.seed = seed (objects dropped into bin 0). The
// description names the object set, count and whether the camera's sensor model is on.
RobotFactory sim_robot_factory(SimConfig config);

}  // namespace pickahead::sim
