#pragma once
// A registered experiment's inputs on the scripted robot (12 objects in bin 0) with tiny models.

#include <memory>
#include <string>

#include "pickahead/experiments/registry.hpp"
#include "pickahead/models/manipulation_model_handle.hpp"
#include "pickahead/models/transition_model_handle.hpp"
#include "scripted_robot.hpp"

namespace pickahead::test {

inline ExperimentInputs scripted_inputs(const ManipulationModelHandle& manipulation, const std::string& manipulation_path,
                                        const TransitionModelHandle& transition, std::uint64_t seed) {
  ExperimentInputs inputs;
  inputs.robots.make = [](std::uint64_t) -> std::unique_ptr<Robot> {
    auto robot = std::make_unique<ScriptedRobot>();
    robot->objects = {12, 0};
    return robot;
  };
  inputs.count = 12;
  inputs.seed = seed;
  inputs.manipulation = &manipulation;
  inputs.manipulation_path = manipulation_path;
  inputs.transition = &transition;
  inputs.transition_path = "t.pt";
  inputs.samples = 2;
  return inputs;
}

}  // namespace pickahead::test
