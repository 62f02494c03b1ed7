#pragma once
// Does any single action take the middle cube of `row3` (or several objects) first? Every action M ranks
// highest and a coarse grid of the others, each executed from the scene as it starts (the world restored
// between them), and which objects each one takes out of the bin. It judges the actions by where the
// objects end up: what only a simulation knows, so it serves evaluation only (`experiment planning
// --check-scene`).

#include <functional>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pickahead/agent/learned_policy.hpp"
#include "pickahead/robot/robot.hpp"

namespace pickahead {

struct SceneCheckConfig {
  int top = 60;         // M's best actions by psi (no spread)
  int grid_stride = 4;  // every this many cells along v and u, all rotations and primitives
};

// Where an object is (the simulation's truth).
struct ObjectPlace {
  double x_m = 0.0, y_m = 0.0;
  int bin = -1;  // -1: in none
};

struct SceneCheck {
  int actions = 0;  // single actions tried
  std::map<std::string, int> counts;  // "grasp: the middle object removed", ... -> actions
  nlohmann::json removing = nlohmann::json::array();  // every action that removed something
  std::size_t middle_object = 0;  // index of the middle object of a row of three (the object count otherwise)
};

// Bin 0 of `robot` as it is now, which is where it is left. `objects` tells where the objects are.
SceneCheck check_single_actions(Robot& robot, const std::function<std::vector<ObjectPlace>()>& objects,
                                const ManipulationModelHandle& manipulation, const LearnedPolicyConfig& policy,
                                const SceneCheckConfig& check);

}  // namespace pickahead
