#pragma once
// Shared by the reward-map, learned-policy and lower-confidence-bound tests: a synthetic bin image with
// a few blocks, and reward maps made by hand on it, so that a policy's choice can be checked without a
// network.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <random>
#include <vector>

#include "pickahead/agent/learned_policy.hpp"
#include "pickahead/rewards/reward_maps.hpp"
#include "pickahead/models/manipulation_model.hpp"
#include "pickahead/robot/gripper.hpp"

namespace pickahead::test {

// A synthetic bin image at 1000 px/m (196 x 305 px: the inner area plus a 12 mm margin): floor, a few
// boxes, and some missing pixels.
struct Block {
  double x, y, half_x, half_y, height, yaw;
};

inline OrthographicImage bin_image(const BinGeometry& bin, const std::vector<Block>& blocks, double camera_yaw = 0.0) {
  OrthographicImage image(196, 305, 1000.0, 0.22, 0.41, {bin.center_x_m, bin.center_y_m, 0.35, camera_yaw});
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int v = 0; v < image.height(); ++v) {
    for (int u = 0; u < image.width(); ++u) {
      double wx, wy;
      image.image_to_world(image.point_of_pixel(u, v), wx, wy);
      double height = 0.0;
      for (const auto& b : blocks) {
        const double c = std::cos(b.yaw), s = std::sin(b.yaw);
        const double lx = c * (wx - b.x) + s * (wy - b.y), ly = -s * (wx - b.x) + c * (wy - b.y);
        if (std::abs(lx) <= b.half_x && std::abs(ly) <= b.half_y) height = std::max(height, b.height);
      }
      if (!bin.contains_xy(wx, wy)) height = bin.wall_height_m;  // the wall tops in the margin
      image.at(u, v) = unit(rng) < 0.01 ? 0.0f : static_cast<float>(0.35 - height);
    }
  }
  return image;
}

inline BinGeometry test_bin() {
  BinGeometry bin;
  bin.center_x_m = -0.1;
  bin.center_y_m = 0.05;
  return bin;
}

inline std::vector<Block> test_blocks(const BinGeometry& bin) {
  const double x = bin.center_x_m, y = bin.center_y_m;
  return {{x - 0.03, y + 0.05, 0.0125, 0.0125, 0.025, 0.3},
          {x + 0.04, y - 0.06, 0.02, 0.035, 0.04, -0.5},
          {x + 0.00, y - 0.01, 0.0125, 0.0125, 0.05, 1.0},
          {x - 0.05, y - 0.10, 0.03, 0.01, 0.015, 0.0}};
}

// Hand-made maps on an empty bin image: psi = 0.1 and types (0.5, 0.5, 0) everywhere, for tests to
// raise the few cells that matter.
struct HandMade {
  BinGeometry bin = test_bin();
  OrthographicImage image = bin_image(bin, {});
  RewardMaps maps;

  HandMade() {
    maps = RewardMaps::zeros(reward_map_geometry(image, ManipulationModelConfig{}, RewardMapConfig{}));
    std::fill(maps.rewards.begin(), maps.rewards.end(), 0.1f);
    set_types_everywhere(0.5f, 0.5f, 0.0f);
  }
  float& reward(const MapIndex& i) {
    return maps.rewards[maps.offset(i.rotation, index_of(i.primitive), primitive_count, i.v, i.u)];
  }
  void set_types(int r, int v, int u, float fail, float one, float two) {
    maps.types[maps.offset(r, 0, 3, v, u)] = fail;
    maps.types[maps.offset(r, 1, 3, v, u)] = one;
    maps.types[maps.offset(r, 2, 3, v, u)] = two;
  }
  void set_types_everywhere(float fail, float one, float two) {
    const auto& g = maps.geometry;
    for (int r = 0; r < g.rotations(); ++r)
      for (int v = 0; v < g.rows; ++v)
        for (int u = 0; u < g.cols; ++u) set_types(r, v, u, fail, one, two);
  }
  // A cell near the bin centre (offset in cells along the map axes).
  MapIndex central(int rotation, Primitive p, int dv = 0, int du = 0) const {
    return {rotation, p, maps.geometry.rows / 2 + dv, maps.geometry.cols / 2 + du};
  }
  // A cell inside the bin whose fingers hit a wall for primitive p (searching outwards along u).
  MapIndex at_wall(int rotation, Primitive p) const {
    const auto& g = maps.geometry;
    for (int u = g.cols / 2; u < g.cols; ++u) {
      const Pose pose = g.pose(image, rotation, g.rows / 2, u);
      Action a{pose, p, 0};
      if (bin.contains_xy(pose.x, pose.y) && fingers_hit_wall(a, bin)) return {rotation, p, g.rows / 2, u};
    }
    ADD_FAILURE() << "no wall cell found";
    return {};
  }
  std::optional<PolicyDecision> choose(const LearnedPolicyConfig& config, std::uint64_t seed = 1,
                                       const std::vector<Action>& failed_grasps = {}) const {
    std::mt19937_64 rng(seed);
    return choose_from_maps(maps, image, bin, 0, config, rng, failed_grasps);
  }
};

inline bool same_index(const MapIndex& a, const MapIndex& b) {
  return a.rotation == b.rotation && a.primitive == b.primitive && a.v == b.v && a.u == b.u;
}

}  // namespace pickahead::test
