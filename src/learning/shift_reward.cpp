// The reward of a shift: how much it raised M's best grasp reward around it.
#include "pickahead/learning/collector.hpp"

#include <algorithm>
#include <cmath>

#include "pickahead/rewards/reward_maps.hpp"

namespace pickahead {

double best_grasp_reward_near(const RewardMaps& m, const OrthographicImage& image, double x_m, double y_m,
                              double radius_m) {
  double best = 0.0;
  for (int r = 0; r < m.geometry.rotations(); ++r) {
    for (int v = 0; v < m.geometry.rows; ++v) {
      for (int u = 0; u < m.geometry.cols; ++u) {
        const Pose p = m.geometry.pose(image, r, v, u);
        if (std::abs(p.x - x_m) > radius_m || std::abs(p.y - y_m) > radius_m) continue;
        for (int g = 0; g < grasp_primitive_count; ++g) best = std::max(best, double(m.reward(r, primitive_from_index(g), v, u)));
      }
    }
  }
  return best;
}

double shift_reward(const ManipulationModelHandle& model, const OrthographicImage& before,
                    const OrthographicImage& after, const Action& shift, double radius_m, const RewardMapConfig& maps,
                    double noise_margin) {
  const auto best_near = [&](const OrthographicImage& image) {
    return best_grasp_reward_near(compute_reward_maps(model, image, maps), image, shift.pose.x, shift.pose.y, radius_m);
  };
  return std::clamp(best_near(after) - best_near(before) - noise_margin, 0.0, 1.0);
}

}  // namespace pickahead
