#include "pickahead/sim/robot_factory.hpp"

#include "pickahead/sim/sim_robot.hpp"

namespace pickahead::sim {

RobotFactory sim_robot_factory(SimConfig config) {
  RobotFactory factory;
  factory.description = {{"kind", "simulation"},
                         {"object_set", config.scene.object_set},
                         {"object_count", config.scene.object_count},
                         {"sensor_model", config.camera.sensor_model}};
  factory.make = [config](std::uint64_t seed) -> std::unique_ptr<Robot> {
    SimConfig scene = config;
    scene.seed = seed;
    return std::make_unique<SimRobot>(scene);
  };
  return factory;
}

}  // namespace pickahead::sim
