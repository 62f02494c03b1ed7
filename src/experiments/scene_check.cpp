#include "pickahead/experiments/scene_check.hpp"

#include <algorithm>
#include <memory>
#include <string>
#include <utility>

#include "pickahead/rewards/reward_maps.hpp"
#include "pickahead/robot/gripper.hpp"

namespace pickahead {

namespace {

// The middle object of a row of three: the one between the others along the row's longest extent.
std::size_t middle_of_row(const std::vector<ObjectPlace>& start) {
  if (start.size() != 3) return start.size();
  const auto spread = [&](auto key) {
    double lo = 1e9, hi = -1e9;
    for (const auto& o : start) lo = std::min(lo, key(o)), hi = std::max(hi, key(o));
    return hi - lo;
  };
  const bool along_y = spread([](const ObjectPlace& o) { return o.y_m; }) > spread([](const ObjectPlace& o) { return o.x_m; });
  std::vector<std::size_t> order = {0, 1, 2};
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return along_y ? start[a].y_m < start[b].y_m : start[a].x_m < start[b].x_m;
  });
  return order[1];
}

}  // namespace

SceneCheck check_single_actions(Robot& robot, const std::function<std::vector<ObjectPlace>()>& objects,
                                const ManipulationModelHandle& manipulation, const LearnedPolicyConfig& policy,
                                const SceneCheckConfig& check) {
  const OrthographicImage image = robot.take_image(0);
  const BinGeometry bin = robot.bin(0);
  const RewardMapGeometry geometry = reward_map_geometry(image, manipulation.config(), policy.maps);
  const RewardMaps maps = compute_reward_maps(manipulation, image, policy.maps, cells_in_bin(geometry, image, bin));
  LearnedPolicyConfig all = policy;
  all.empty_below_reward = 0.0;
  all.failed_grasp_radius_m = 0.0;
  std::vector<std::pair<std::string, Action>> actions;
  for (const RankedAction& r : ranked_actions(maps, image, bin, 0, all, check.top, CandidateSpread{0.0, 0.0, 1})) {
    actions.emplace_back("top", r.action);
  }
  for (int r = 0; r < geometry.rotations(); ++r) {
    for (int v = 0; v < geometry.rows; v += check.grid_stride) {
      for (int u = 0; u < geometry.cols; u += check.grid_stride) {
        const Pose pose = geometry.pose(image, r, v, u);
        if (!bin.contains_xy(pose.x, pose.y)) continue;
        for (int p = 0; p < primitive_count; ++p) {
          const Action a = map_action(geometry, image, {r, primitive_from_index(p), v, u}, 0, all.height);
          if (!fingers_hit_wall(a, bin)) actions.emplace_back("grid", a);
        }
      }
    }
  }
  SceneCheck result;
  result.actions = static_cast<int>(actions.size());
  result.middle_object = middle_of_row(objects());
  const std::shared_ptr<const RobotState> saved = robot.save_state();
  for (const auto& [source, action] : actions) {
    robot.restore_state(*saved);
    const Outcome outcome = robot.execute(action);
    std::vector<int> gone;
    const std::vector<ObjectPlace> after = objects();
    for (std::size_t i = 0; i < after.size(); ++i) {
      if (after[i].bin != 0) gone.push_back(static_cast<int>(i));
    }
    const std::string kind = outcome.refused_collision ? "refused"
                             : gone.empty()            ? "nothing removed"
                             : gone.size() > 1         ? std::to_string(gone.size()) + " objects removed"
                             : static_cast<std::size_t>(gone.front()) == result.middle_object ? "the middle object removed"
                                                                                               : "an outer object removed";
    ++result.counts[(is_grasp(action.primitive) ? "grasp: " : "shift: ") + kind];
    if (!gone.empty()) {
      result.removing.push_back({{"source", source}, {"primitive", to_string(action.primitive)}, {"x_m", action.pose.x},
                                 {"y_m", action.pose.y}, {"yaw_rad", action.pose.a}, {"removed", gone},
                                 {"reward", outcome.reward}});
    }
  }
  robot.restore_state(*saved);
  return result;
}

}  // namespace pickahead
