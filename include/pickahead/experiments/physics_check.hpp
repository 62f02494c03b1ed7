#pragma once
// `experiment physics`: how close the simulated arm and contacts come to a real arm and bin, measured
// over grasps and shifts in piles (blocks and mixed), edge grasps at set depths and shifts on a lone
// cube, each figure beside its bound (docs/simulation.md, "Fidelity"). It reads what only a
// simulation knows (penetrations, object poses): evaluation only.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pickahead/sim/sim_config.hpp"

namespace pickahead {

struct PhysicsCheckConfig {
  std::uint64_t seed = 2000;
  int episodes = 6;           // per object set (40 blocks, 25 mixed), a fresh pile each (about 250 actions)
  int actions = 60;           // per episode at most (a bin the heuristic finds empty ends it early)
  double shift_share = 0.25;  // of the pile actions: a shift at the heuristic's grasp point instead
  int edge_trials = 20;       // per finger depth below a cube's top
  int shift_trials = 10;      // per shift kind (on the top, against the side)
  sim::SimConfig sim;         // physics and camera; the scene is set by each part

  static const ConfigSchema<PhysicsCheckConfig>& schema();
};

// One measured figure beside its bound.
struct PhysicsFigure {
  std::string name;   // "penetration during an action, max"
  double value = 0.0;
  std::string unit;   // "mm", "N", "%", "m/s", ...
  std::string bound;  // "<= 1", "" for none
  bool within = true; // value meets the bound (true without one)
};

struct PhysicsCheck {
  std::vector<PhysicsFigure> figures;
  nlohmann::json details = nlohmann::json::object();  // per part: the counts behind the figures
  int actions = 0;         // pile actions executed
  long long physics_steps = 0;

  bool all_within() const;
  // {"rows": [{figure, value, unit, bound, within}...], "details": ..., "all_within": ...}
  nlohmann::json to_json() const;
};

// Progress: called after each unit of work with (done, total, what is running).
using PhysicsProgress = std::function<void(long long done, long long total, const std::string& detail)>;

// The pile, edge and shift parts.
PhysicsCheck run_physics_check(const PhysicsCheckConfig& config, const PhysicsProgress& progress = {});

// The figure helpers the parts share (also for the row3 part with M in physics_row3.hpp).
PhysicsFigure figure_at_most(std::string name, double value, std::string unit, double bound);
PhysicsFigure figure_at_least(std::string name, double value, std::string unit, double bound);
PhysicsFigure figure(std::string name, double value, std::string unit);

}  // namespace pickahead
