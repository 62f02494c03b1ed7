#include "pickahead/experiments/physics_check.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <utility>

#include "pickahead/agent/policy.hpp"
#include "pickahead/robot/action_height.hpp"
#include "pickahead/robot/gripper.hpp"
#include "pickahead/sim/object_sets.hpp"
#include "pickahead/sim/sim_robot.hpp"
#include "pickahead/stats/summary.hpp"

namespace pickahead {

namespace {

using stats::mean;

constexpr double mm_per_m = 1000.0;
constexpr double cube_size_m = 0.025;  // of the blocks set
// The bounds (docs/simulation.md, "Fidelity").
constexpr double penetration_in_action_bound_mm = 1.0;
constexpr double penetration_at_rest_bound_mm = 0.2;
constexpr double force_overshoot_bound_n = 3.0;
constexpr double release_speed_bound_m_per_s = 0.1;
constexpr double shallow_edge_depth_m = 0.002, deep_edge_depth_m = 0.010;
constexpr double shallow_edge_lift_bound = 0.10, deep_edge_lift_bound = 0.99;
constexpr double drag_bound_m = 0.015, push_bound_m = 0.025;

// The q-quantile (0..1) of `values` by the nearest rank; 0 for none.
double quantile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(values.size())));
  return values[std::min(values.size() - 1, rank == 0 ? 0 : rank - 1)];
}
double largest(const std::vector<double>& values) {
  return values.empty() ? 0.0 : *std::max_element(values.begin(), values.end());
}

struct PileTally {
  std::vector<double> penetration_action_m, penetration_rest_m, stop_force_n, overshoot_n, disturbance_m,
      release_m_per_s, grasp_steps, shift_steps;
  std::array<double, sim::action_phase_count> deepest_by_phase_m{};  // where the deepest penetrations happen
  std::array<long long, sim::action_phase_count> steps_by_phase{};
  int grasps = 0, shifts = 0, held = 0, stopped_by_force = 0, lost = 0, resets = 0, refused = 0;
};

// Grasps at the heuristic's choice, and now and then a shift at the same place instead; what each did.
void act_in_piles(const PhysicsCheckConfig& config, const std::string& set, int count, PileTally& tally,
                  const std::function<void(const std::string&)>& after_episode) {
  for (int episode = 0; episode < config.episodes; ++episode) {
    sim::SimConfig sim = config.sim;
    sim.scene.object_set = set;
    sim.scene.object_count = count;
    sim.seed = config.seed + static_cast<std::uint64_t>(episode);
    sim::SimRobot robot(sim);
    std::mt19937_64 rng(sim.seed);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    HeuristicPolicy heuristic;
    const BinGeometry bin = robot.bin(0);
    const double stop_force_of[2] = {sim.physics.grasp_stop_force_n, sim.physics.shift_stop_force_n};
    for (int k = 0; k < config.actions; ++k) {
      const OrthographicImage image = robot.take_image(0);
      if (bin_looks_empty(image, bin)) break;
      std::optional<Action> action = heuristic.choose(image, bin, 0, rng);
      if (!action) break;
      const bool shift = unit(rng) < config.shift_share;
      if (shift) {
        action->primitive = unit(rng) < 0.5 ? Primitive::shift_x : Primitive::shift_y;
        action->pose.z = action_height(image, action->pose.x, action->pose.y, action->pose.a, action->primitive);
        if (fingers_hit_wall(*action, bin)) continue;
      }
      const std::vector<sim::ObjectState> before = robot.objects();
      const Outcome outcome = robot.execute(*action);
      const sim::ActionTrace& trace = robot.last_action_trace();
      const std::vector<sim::ObjectState> after = robot.objects();
      tally.lost += outcome.objects_lost;
      tally.resets += outcome.physics_reset ? 1 : 0;
      if (outcome.refused_collision || outcome.physics_reset) {
        tally.refused += outcome.refused_collision ? 1 : 0;
        continue;
      }
      (shift ? tally.shifts : tally.grasps) += 1;
      (shift ? tally.shift_steps : tally.grasp_steps).push_back(static_cast<double>(trace.physics_steps));
      tally.penetration_action_m.push_back(trace.deepest_penetration_m);
      auto& deepest = tally.deepest_by_phase_m[static_cast<std::size_t>(trace.deepest_penetration_phase)];
      deepest = std::max(deepest, trace.deepest_penetration_m);
      for (std::size_t p = 0; p < tally.steps_by_phase.size(); ++p) tally.steps_by_phase[p] += trace.phase_steps[p];
      tally.penetration_rest_m.push_back(robot.deepest_penetration_m());
      if (trace.descent_stopped_by_force) {
        ++tally.stopped_by_force;
        tally.stop_force_n.push_back(trace.descent_stop_force_n);
        tally.overshoot_n.push_back(trace.descent_peak_force_n - stop_force_of[shift ? 1 : 0]);
      }
      if (!shift && outcome.reward > 0.5) {
        ++tally.held;
        tally.release_m_per_s.push_back(trace.release_speed_m_per_s);
      }
      // What T has to predict: how far the objects that stayed in the bin moved.
      if (!shift) {
        for (std::size_t i = 0; i < before.size() && i < after.size(); ++i) {
          if (before[i].bin != 0 || after[i].bin != 0) continue;
          tally.disturbance_m.push_back(std::hypot(after[i].x - before[i].x, after[i].y - before[i].y,
                                                   after[i].z - before[i].z));
        }
      }
    }
    after_episode(set + " seed " + std::to_string(sim.seed));
  }
}

// Of `trials` grasps with the finger tips `depth_m` below a lone cube's top (jittered a little in place
// and yaw), the share that lifted it.
double edge_lift_rate(const PhysicsCheckConfig& config, double depth_m, int trials) {
  int lifted = 0;
  for (int t = 0; t < trials; ++t) {
    sim::SimConfig sim = config.sim;
    sim.scene.object_count = 0;
    sim.seed = config.seed + static_cast<std::uint64_t>(t);
    sim::SimRobot robot(sim);
    const BinGeometry b = robot.bin(0);
    std::mt19937_64 rng(sim.seed);
    std::uniform_real_distribution<double> offset(-0.003, 0.003), turn(-0.05, 0.05);
    robot.place_objects(0, {{sim::make_object("block", rng), b.center_x_m, b.center_y_m, turn(rng)}});
    const sim::ObjectState cube = robot.objects().at(0);
    Action action;
    action.primitive = Primitive::grasp_050;
    action.pose = {cube.x + offset(rng), cube.y + offset(rng), cube.z + cube_size_m / 2 - depth_m, cube.yaw + turn(rng)};
    lifted += robot.execute(action).reward > 0.5 ? 1 : 0;
  }
  return trials > 0 ? static_cast<double>(lifted) / trials : 0.0;
}

struct ShiftTally {
  std::vector<double> moved_m;  // along the shift direction
  double lowest_tip_z_m = 1e9;
};

// Shifts of a lone cube (random yaw and a little offset): from its top (`on_top`), or starting 2.4 cm
// behind it so that the closed fingers push its side.
ShiftTally shift_lone_cubes(const PhysicsCheckConfig& config, bool on_top) {
  ShiftTally tally;
  for (int t = 0; t < config.shift_trials; ++t) {
    sim::SimConfig sim = config.sim;
    sim.scene.object_count = 0;
    sim.seed = config.seed + 100 + static_cast<std::uint64_t>(t);
    sim::SimRobot robot(sim);
    const BinGeometry b = robot.bin(0);
    std::mt19937_64 rng(sim.seed);
    std::uniform_real_distribution<double> yaw(-std::numbers::pi, std::numbers::pi), offset(-0.002, 0.002);
    robot.place_objects(0, {{sim::make_object("block", rng), b.center_x_m, b.center_y_m, yaw(rng)}});
    const sim::ObjectState cube = robot.objects().at(0);
    const double a = cube.yaw;
    const Primitive primitive = t % 2 == 0 ? Primitive::shift_x : Primitive::shift_y;
    const double d = primitive == Primitive::shift_x ? a : a + std::numbers::pi / 2;  // the shift's direction
    const double behind = on_top ? 0.0 : 0.024;
    const double x = cube.x - behind * std::cos(d) + offset(rng), y = cube.y - behind * std::sin(d) + offset(rng);
    const OrthographicImage image = robot.take_image(0);
    Action action;
    action.primitive = primitive;
    action.pose = {x, y, action_height(image, x, y, a, primitive), a};
    robot.execute(action);
    tally.lowest_tip_z_m = std::min(tally.lowest_tip_z_m, robot.last_action_trace().descent_stop_z_m);
    robot.take_image(0);
    const sim::ObjectState moved = robot.objects().at(0);
    tally.moved_m.push_back((moved.x - cube.x) * std::cos(d) + (moved.y - cube.y) * std::sin(d));
  }
  return tally;
}

}  // namespace

const ConfigSchema<PhysicsCheckConfig>& PhysicsCheckConfig::schema() {
  using C = PhysicsCheckConfig;
  static const auto schema =
      ConfigSchema<C>()
          .field("seed", &C::seed, 0, 2147483647, "first scene's seed (each episode and trial the next)")
          .field("episodes", &C::episodes, 0, 1000, "piles per object set (40 blocks, 25 mixed)")
          .field("actions", &C::actions, 1, 10000, "actions per pile at most")
          .field("shift_share", &C::shift_share, 0.0, 1.0, "share of shifts among the pile actions")
          .field("edge_trials", &C::edge_trials, 0, 10000, "edge grasps per finger depth")
          .field("shift_trials", &C::shift_trials, 0, 10000, "shifts of a lone cube per kind")
          .object("sim", &C::sim, sim::SimConfig::schema(), "the simulation (its scene is set by each part)");
  return schema;
}

PhysicsFigure figure_at_most(std::string name, double value, std::string unit, double bound) {
  char text[32];
  std::snprintf(text, sizeof text, "<= %g", bound);
  return {std::move(name), value, std::move(unit), text, value <= bound};
}

PhysicsFigure figure_at_least(std::string name, double value, std::string unit, double bound) {
  char text[32];
  std::snprintf(text, sizeof text, ">= %g", bound);
  return {std::move(name), value, std::move(unit), text, value >= bound};
}

PhysicsFigure figure(std::string name, double value, std::string unit) { return {std::move(name), value, std::move(unit), "", true}; }

bool PhysicsCheck::all_within() const {
  return std::all_of(figures.begin(), figures.end(), [](const PhysicsFigure& f) { return f.within; });
}

nlohmann::json PhysicsCheck::to_json() const {
  nlohmann::json rows = nlohmann::json::array();
  for (const PhysicsFigure& f : figures) {
    rows.push_back({{"figure", f.name}, {"value", f.value}, {"unit", f.unit}, {"bound", f.bound}, {"within", f.within}});
  }
  return {{"rows", rows}, {"details", details}, {"all_within", all_within()}, {"actions", actions},
          {"physics_steps", physics_steps}};
}

PhysicsCheck run_physics_check(const PhysicsCheckConfig& config, const PhysicsProgress& progress) {
  config.sim.validate();
  PhysicsCheck check;
  const long long total = 2LL * config.episodes + 3;
  long long done = 0;
  const auto step = [&](const std::string& detail) {
    ++done;
    if (progress) progress(done, total, detail);
  };
  PileTally pile;
  act_in_piles(config, "blocks", 40, pile, step);
  act_in_piles(config, "mixed", 25, pile, step);
  check.actions = pile.grasps + pile.shifts;
  const auto count = [](const std::vector<double>& v) { return static_cast<int>(v.size()); };
  auto& f = check.figures;
  if (check.actions > 0) {  // a part that did not run has no figures
    f.push_back(figure_at_most("penetration during an action, max", mm_per_m * largest(pile.penetration_action_m), "mm",
                               penetration_in_action_bound_mm));
    f.push_back(figure("penetration during an action, 95th percentile", mm_per_m * quantile(pile.penetration_action_m, 0.95), "mm"));
    f.push_back(figure_at_most("penetration at rest, max", mm_per_m * largest(pile.penetration_rest_m), "mm",
                               penetration_at_rest_bound_mm));
    f.push_back(figure("descents stopped by the force", pile.stopped_by_force * 100.0 / std::max(1, check.actions), "%"));
    f.push_back(figure("force at the stop, max", largest(pile.stop_force_n), "N"));
    f.push_back(figure_at_most("force overshoot over the threshold, max", largest(pile.overshoot_n), "N",
                               force_overshoot_bound_n));
    f.push_back(figure("force overshoot, 95th percentile", quantile(pile.overshoot_n, 0.95), "N"));
    f.push_back(figure("disturbance of the objects left, per grasp, mean", mm_per_m * mean(pile.disturbance_m), "mm"));
    f.push_back(figure("disturbance, 95th percentile", mm_per_m * quantile(pile.disturbance_m, 0.95), "mm"));
    f.push_back(figure_at_most("release speed of held objects, max", largest(pile.release_m_per_s), "m/s",
                               release_speed_bound_m_per_s));
    f.push_back(figure_at_most("objects lost", pile.lost, "", 0));
    f.push_back(figure("grasps that held", pile.held * 100.0 / std::max(1, pile.grasps), "%"));
    f.push_back(figure("physics steps per grasp, mean", mean(pile.grasp_steps), ""));
    f.push_back(figure("physics steps per shift, mean", mean(pile.shift_steps), ""));
    for (const long long steps : pile.steps_by_phase) check.physics_steps += steps;
  }
  nlohmann::json by_phase = nlohmann::json::object();
  for (int p = 0; p < sim::action_phase_count; ++p) {
    const auto phase = static_cast<sim::ActionPhase>(p);
    by_phase[sim::to_string(phase)] = {{"deepest_penetration_mm", mm_per_m * pile.deepest_by_phase_m[static_cast<std::size_t>(p)]},
                                       {"physics_steps", pile.steps_by_phase[static_cast<std::size_t>(p)]}};
  }
  check.details["phases"] = by_phase;
  check.details["piles"] = {{"grasps", pile.grasps}, {"shifts", pile.shifts}, {"held", pile.held},
                            {"stopped_by_force", pile.stopped_by_force}, {"objects_lost", pile.lost},
                            {"physics_resets", pile.resets}, {"refused", pile.refused},
                            {"disturbance_samples", count(pile.disturbance_m)}};

  const double shallow = edge_lift_rate(config, shallow_edge_depth_m, config.edge_trials);
  const double deep = edge_lift_rate(config, deep_edge_depth_m, config.edge_trials);
  step("edge grasps");
  if (config.edge_trials > 0) {
    f.push_back(figure_at_most("edge grasps 2 mm below the top that lift the cube", 100 * shallow, "%",
                               100 * shallow_edge_lift_bound));
    f.push_back(figure_at_least("edge grasps 10 mm below the top that lift the cube", 100 * deep, "%",
                                100 * deep_edge_lift_bound));
  }
  check.details["edge_trials"] = config.edge_trials;

  const ShiftTally drag = shift_lone_cubes(config, true);
  step("shifts on a cube's top");
  const ShiftTally push = shift_lone_cubes(config, false);
  step("shifts against a cube's side");
  const auto smallest = [](const std::vector<double>& v) { return v.empty() ? 0.0 : *std::min_element(v.begin(), v.end()); };
  if (config.shift_trials > 0) {
    f.push_back(figure_at_least("cube dragged by a shift on its top, least", 100 * smallest(drag.moved_m), "cm",
                                100 * drag_bound_m));
    f.push_back(figure("cube dragged by a shift on its top, mean", 100 * mean(drag.moved_m), "cm"));
    f.push_back(figure_at_least("cube pushed by a shift against its side, least", 100 * smallest(push.moved_m), "cm",
                                100 * push_bound_m));
    f.push_back(figure_at_least("lowest finger tip of a shift", 1000 * std::min(drag.lowest_tip_z_m, push.lowest_tip_z_m),
                                "mm above the floor", 0.0));
  }
  check.details["shift_trials"] = config.shift_trials;
  return check;
}

}  // namespace pickahead
