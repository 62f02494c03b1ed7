#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "pickahead/agent/policy.hpp"
#include "pickahead/robot/gripper.hpp"

namespace pickahead {
namespace {

// A synthetic bin image: floor everywhere, plus boxes given by centre, half extents and yaw.
struct Block {
  double x, y, half_x, half_y, height, yaw;
};

OrthographicImage bin_image(const BinGeometry& bin, const std::vector<Block>& blocks) {
  OrthographicImage image(196, 305, 1000.0, 0.22, 0.41, {bin.center_x_m, bin.center_y_m, 0.35, 0.0});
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
      image.at(u, v) = static_cast<float>(0.35 - height);
    }
  }
  return image;
}

BinGeometry test_bin() {
  BinGeometry bin;
  bin.center_x_m = -0.1;
  return bin;
}

TEST(BinLooksEmpty, FloorIsEmptyABlockIsNot) {
  const BinGeometry bin = test_bin();
  EXPECT_TRUE(bin_looks_empty(bin_image(bin, {}), bin));
  EXPECT_FALSE(bin_looks_empty(bin_image(bin, {{-0.1, 0.0, 0.0125, 0.0125, 0.025, 0.0}}), bin));
}

TEST(RandomPolicy, ActionsStayInTheBinAndUseOnlyGrasps) {
  const BinGeometry bin = test_bin();
  const OrthographicImage image = bin_image(bin, {});
  RandomPolicy policy;
  std::mt19937_64 rng(42);
  std::array<int, grasp_primitive_count> used{};
  for (int i = 0; i < 400; ++i) {
    const auto action = policy.choose(image, bin, 0, rng);
    ASSERT_TRUE(action.has_value());
    EXPECT_TRUE(bin.contains_xy(action->pose.x, action->pose.y)) << describe(action->pose);
    EXPECT_LE(std::abs(action->pose.a), std::numbers::pi / 2);
    ASSERT_TRUE(is_grasp(action->primitive));
    ++used[static_cast<std::size_t>(index_of(action->primitive))];
    EXPECT_GT(action->pose.z, 0.0);
  }
  for (const int n : used) EXPECT_GT(n, 60);  // roughly uniform over the four grasps
}

TEST(HeuristicPolicy, GraspsALoneBoxAcrossItsNarrowSideAtItsCentre) {
  const BinGeometry bin = test_bin();
  std::mt19937_64 rng(42);
  for (int trial = 0; trial < 20; ++trial) {
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    // A 4 x 2 cm brick, 2 cm high, somewhere in the middle of the bin, at a random yaw.
    const Block brick{bin.center_x_m + 0.03 * unit(rng), 0.06 * unit(rng), 0.02, 0.01, 0.02, 1.5 * unit(rng)};
    HeuristicPolicy policy;
    const auto action = policy.choose(bin_image(bin, {brick}), bin, 0, rng);
    ASSERT_TRUE(action.has_value());
    EXPECT_NEAR(action->pose.x, brick.x, 0.004);
    EXPECT_NEAR(action->pose.y, brick.y, 0.004);
    // Closing direction along the brick's short side (its local y), up to a half turn.
    const double across = std::remainder(action->pose.a - (brick.yaw + std::numbers::pi / 2), std::numbers::pi);
    EXPECT_LT(std::abs(across), 0.1) << "yaw " << action->pose.a << " brick " << brick.yaw;
    EXPECT_EQ(action->primitive, Primitive::grasp_050);  // 2 cm wide + 1 cm clearance each side
    EXPECT_GT(action->pose.z, 0.002);
    EXPECT_LT(action->pose.z, 0.02);
  }
}

TEST(HeuristicPolicy, PrefersTheHigherOfTwoObjectsAndAvoidsWalls) {
  const BinGeometry bin = test_bin();
  std::mt19937_64 rng(1);
  HeuristicPolicy policy;
  const Block low{bin.center_x_m - 0.03, 0.05, 0.0125, 0.0125, 0.025, 0.0};
  const Block high{bin.center_x_m + 0.03, -0.05, 0.0125, 0.0125, 0.04, 0.3};
  const auto action = policy.choose(bin_image(bin, {low, high}), bin, 0, rng);
  ASSERT_TRUE(action.has_value());
  EXPECT_NEAR(action->pose.x, high.x, 0.004);
  EXPECT_NEAR(action->pose.y, high.y, 0.004);
  EXPECT_FALSE(fingers_hit_wall(*action, bin));
}

TEST(HeuristicPolicy, SaysEmptyForAnEmptyBin) {
  const BinGeometry bin = test_bin();
  std::mt19937_64 rng(1);
  HeuristicPolicy policy;
  EXPECT_FALSE(policy.choose(bin_image(bin, {}), bin, 0, rng).has_value());
}

TEST(Policies, DecideOnAnObservationAndChooseOnAnImageAgree) {
  const BinGeometry bin = test_bin();
  const OrthographicImage image = bin_image(bin, {{-0.1, 0.0, 0.0125, 0.03, 0.03, 0.3}});
  HeuristicPolicy policy;
  std::mt19937_64 rng(1);
  const auto action = policy.choose(image, bin, 1, rng);
  const auto choice = policy.decide(Observation::measured(image, 1, bin), rng);
  ASSERT_TRUE(action.has_value());
  ASSERT_TRUE(choice.has_value());
  EXPECT_EQ(choice->action.bin, 1);
  EXPECT_DOUBLE_EQ(choice->action.pose.x, action->pose.x);
  EXPECT_DOUBLE_EQ(choice->action.pose.a, action->pose.a);
  EXPECT_FALSE(choice->estimated_reward.has_value()) << "the heuristic estimates nothing";
}

}  // namespace
}  // namespace pickahead
