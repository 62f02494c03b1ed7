#include "pickahead/experiments/physics_row3.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "pickahead/rewards/reward_maps.hpp"
#include "pickahead/robot/action_height.hpp"
#include "pickahead/robot/gripper.hpp"
#include "pickahead/sim/sim_robot.hpp"
#include "pickahead/stats/summary.hpp"

namespace pickahead {

namespace {

using stats::mean;

// The bounds (docs/simulation.md, "Fidelity").
constexpr double top_grasp_success_bound = 0.10;
constexpr double grasp_after_shift_bound = 0.80;
constexpr int ranked_pool = 100;
constexpr double nothing_reward_bound = 0.01, freed_reward_bound = 0.3;
constexpr double moved_nothing_m = 0.001;  // a shift after which no object moved more than this moved nothing  // M's best actions of all primitives, of which the best grasps are taken

// Index of the middle cube (row3 places them in order of y; a shift may reorder, so by y now).
std::size_t middle_cube(const std::vector<sim::ObjectState>& cubes) {
  std::vector<std::size_t> order = {0, 1, 2};
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return cubes[a].y < cubes[b].y; });
  return order[1];
}

}  // namespace

std::vector<PhysicsFigure> Row3Physics::figures() const {
  const auto rate = [](int k, int n) { return n > 0 ? 100.0 * k / n : 0.0; };
  // shift_reward's formula for each change.
  const auto mean_reward = [&](const std::vector<double>& changes, double margin) {
    std::vector<double> rewards;
    for (const double c : changes) rewards.push_back(std::clamp(c - margin, 0.0, 1.0));
    return mean(rewards);
  };
  std::vector<double> magnitudes;
  for (const double c : noise_change) magnitudes.push_back(std::abs(c));
  std::sort(magnitudes.begin(), magnitudes.end());
  return {figure("shift reward change between two images of an unchanged scene, largest |change|",
                 magnitudes.empty() ? 0.0 : magnitudes.back(), ""),
          figure("shift reward margin", noise_margin, ""),
          figure("shift reward of shifts that moved nothing, without the margin", mean_reward(nothing_change, 0.0), ""),
          figure_at_most("shift reward of shifts that moved nothing, mean", mean_reward(nothing_change, noise_margin), "",
                         nothing_reward_bound),
          figure("shift reward of shifts that freed the middle cube, without the margin", mean_reward(freed_change, 0.0), ""),
          figure_at_least("shift reward of shifts that freed the middle cube, mean", mean_reward(freed_change, noise_margin),
                          "", freed_reward_bound),
          figure_at_most("row3: M's best grasps on the first image that hold", rate(top_grasp_successes, top_grasp_trials),
                         "%", 100 * top_grasp_success_bound),
          figure("row3: middle cube moved away from the wall by the shift, mean", 100 * mean(middle_moved_m), "cm"),
          figure_at_least("row3: grasps of the shifted middle cube that carry it off", rate(grasps_after_shift, shifts), "%",
                          100 * grasp_after_shift_bound)};
}

nlohmann::json Row3Physics::to_json() const {
  return {{"top_grasp_trials", top_grasp_trials}, {"top_grasp_successes", top_grasp_successes}, {"shifts", shifts},
          {"grasps_after_shift", grasps_after_shift}, {"middle_moved_m", middle_moved_m}, {"noise_change", noise_change},
          {"nothing_change", nothing_change}, {"freed_change", freed_change}, {"noise_margin", noise_margin}};
}

Row3Physics check_row3_physics(const Row3PhysicsConfig& config, const ManipulationModelHandle& manipulation,
                               const LearnedPolicyConfig& policy, const PhysicsProgress& progress) {
  Row3Physics result;
  result.noise_margin = config.shift_reward_noise_margin;
  // M's maps over a whole image, as shift_reward computes them, and the best grasp near a pose in them.
  const auto whole_maps = [&](const OrthographicImage& image) { return compute_reward_maps(manipulation, image, policy.maps); };
  const auto best_near = [&](const RewardMaps& maps, const OrthographicImage& image, const Pose& at) {
    return best_grasp_reward_near(maps, image, at.x, at.y, config.shift_reward_radius_m);
  };
  LearnedPolicyConfig all = policy;
  all.empty_below_reward = 0.0;
  for (int scene = 0; scene < config.scenes; ++scene) {
    sim::SimConfig sim = config.sim;
    sim.scene.object_set = std::string(sim::row3_scene_name);
    sim.seed = config.seed + static_cast<std::uint64_t>(scene);
    sim.camera.sensor_model = true;
    sim::SimRobot robot(sim);
    const BinGeometry bin = robot.bin(0);
    const OrthographicImage image = robot.take_image(0);
    const RewardMaps image_maps = whole_maps(image);
    const std::shared_ptr<const RobotState> start = robot.save_state();
    const RewardMapGeometry geometry = reward_map_geometry(image, manipulation.config(), all.maps);
    const RewardMaps maps = compute_reward_maps(manipulation, image, all.maps, cells_in_bin(geometry, image, bin));
    int tried = 0;
    for (const RankedAction& r : ranked_actions(maps, image, bin, 0, all, ranked_pool, CandidateSpread{0.0, 0.0, 1})) {
      if (!is_grasp(r.action.primitive) || tried >= config.top_grasps) continue;
      robot.restore_state(*start);
      const Outcome outcome = robot.execute(r.action);
      ++tried;
      ++result.top_grasp_trials;
      result.top_grasp_successes += outcome.reward > 0.5 ? 1 : 0;
    }
    // A shift on the empty floor on the far side of the bin, which moves nothing.
    robot.restore_state(*start);
    const std::vector<sim::ObjectState> cubes = robot.objects();
    {
      Action nothing;
      nothing.primitive = Primitive::shift_x;
      nothing.pose = {bin.center_x_m + 0.04, bin.center_y_m, 0.0, 0.0};
      nothing.pose.z = action_height(image, nothing.pose.x, nothing.pose.y, 0.0, nothing.primitive);
      robot.execute(nothing);
      const OrthographicImage after_nothing = robot.take_image(0);
      double moved = 0.0;
      const std::vector<sim::ObjectState> now = robot.objects();
      for (std::size_t i = 0; i < now.size(); ++i) {
        moved = std::max(moved, std::hypot(now[i].x - cubes[i].x, now[i].y - cubes[i].y, now[i].z - cubes[i].z));
      }
      if (moved < moved_nothing_m) {
        result.nothing_change.push_back(best_near(whole_maps(after_nothing), after_nothing, nothing.pose) -
                                        best_near(image_maps, image, nothing.pose));
      }
    }
    // The shift the paper's planner finds: the closed fingers on the middle cube's top, away from the
    // wall (the row stands against the low-x wall; shift_x at yaw 0 moves along +x).
    robot.restore_state(*start);
    const std::size_t middle = middle_cube(cubes);
    const OrthographicImage before = robot.take_image(0);  // the unchanged scene again: noise alone
    const sim::ObjectState& m = cubes[middle];
    Action shift;
    shift.primitive = Primitive::shift_x;
    shift.pose = {m.x, m.y, action_height(before, m.x, m.y, 0.0, Primitive::shift_x), 0.0};
    const RewardMaps before_maps = whole_maps(before);
    result.noise_change.push_back(best_near(before_maps, before, shift.pose) - best_near(image_maps, image, shift.pose));
    robot.execute(shift);
    ++result.shifts;
    const OrthographicImage after = robot.take_image(0);
    const double change = best_near(whole_maps(after), after, shift.pose) - best_near(before_maps, before, shift.pose);
    const sim::ObjectState moved = robot.objects().at(middle);
    result.middle_moved_m.push_back(moved.x - m.x);
    // Then across the row, where the wall was in the way: the closing direction along x.
    Action grasp;
    grasp.primitive = Primitive::grasp_050;
    grasp.pose = {moved.x, moved.y, action_height(after, moved.x, moved.y, moved.yaw, grasp.primitive), moved.yaw};
    if (!fingers_hit_wall(grasp, bin)) {
      robot.execute(grasp);
      if (robot.objects().at(middle).bin == 1) {
        ++result.grasps_after_shift;
        result.freed_change.push_back(change);
      }
    }
    if (progress) progress(scene + 1, config.scenes, "row3 seed " + std::to_string(sim.seed));
  }
  return result;
}

}  // namespace pickahead
