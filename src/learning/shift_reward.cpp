// The reward of a shift: how much it raised M's best grasp reward around it.
#include "pickahead/learning/collector.hpp"

#include <algorithm>
#include <cmath>

#include "pickahead/rewards/reward_maps.hpp"

namespace pickahead {

double shift_reward(const ManipulationModelHandle& model, const OrthographicImage& before,
                    const OrthographicImage& after, const Action& shift, double radius_m, const RewardMapConfig& maps) {
  auto best_near = [&](const OrthographicImage& image) {
    const RewardMaps m = compute_reward_maps(model, image, maps);
    double best = 0.0;
    for (int r = 0; r < m.geometry.rotations(); ++r) {
      for (int v = 0; v < m.geometry.rows; ++v) {
        for (int u = 0; u < m.geometry.cols; ++u) {
          const Pose p = m.geometry.pose(image, r, v, u);
          if (std::abs(p.x - shift.pose.x) > radius_m || std::abs(p.y - shift.pose.y) > radius_m) continue;
          for (int g = 0; g < grasp_primitive_count; ++g) best = std::max(best, double(m.reward(r, primitive_from_index(g), v, u)));
        }
      }
    }
    return best;
  };
  return std::clamp(best_near(after) - best_near(before), 0.0, 1.0);
}

}  // namespace pickahead
