// The grasp-rate experiment's attempt hook and the picture of a grasp.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "pickahead/experiments/grasp_rate.hpp"
#include "pickahead/robot/gripper.hpp"
#include "pickahead/sim/robot_factory.hpp"

namespace pickahead {
namespace {

using Rgb = std::array<std::uint8_t, 3>;

Rgb pixel(const RgbImage& picture, int u, int v) {
  const auto k = 3 * (static_cast<std::size_t>(v) * static_cast<std::size_t>(picture.width) + static_cast<std::size_t>(u));
  return {picture.rgb[k], picture.rgb[k + 1], picture.rgb[k + 2]};
}
bool is_red(const Rgb& c) { return c[0] > 200 && c[1] < 60 && c[2] < 60; }
bool is_grey(const Rgb& c) { return c[0] == c[1] && c[1] == c[2]; }

// Floor at 0.35 m with a 40 x 20 mm box (long along image x) at the centre of a 1000 px/m image.
OrthographicImage box_image() {
  OrthographicImage image(200, 200, 1000.0, 0.22, 0.41, {0.0, 0.0, 0.35, 0.0});
  for (float& d : image.data()) d = 0.35f;
  for (int v = 90; v < 110; ++v) {
    for (int u = 80; u < 120; ++u) image.at(u, v) = 0.32f;
  }
  return image;
}

TEST(GraspPicture, FingersAtThePreShapedOpeningAroundTheCentre) {
  const OrthographicImage image = box_image();
  Action grasp;
  grasp.primitive = Primitive::grasp_070;
  double x = 0.0, y = 0.0;
  image.image_to_world(image.point_of_pixel(99.5, 99.5), x, y);  // between the centre pixels
  grasp.pose = {x, y, 0.02, 0.0};
  constexpr int size_px = 120;  // 0.12 m: 1 px per mm
  const RgbImage picture = grasp_picture(image, grasp, 0.12, size_px);
  ASSERT_EQ(picture.width, size_px);
  ASSERT_EQ(picture.height, size_px);
  // Inner finger faces 35 mm either side of the centre, outer faces one finger thickness further.
  const int inner = static_cast<int>(std::lround(pre_shaped_opening_m(Primitive::grasp_070) / 2 * 1000));
  const int outer = inner + static_cast<int>(std::lround(2 * GripperGeometry::finger_half_thickness_m * 1000));
  for (const int u : {60 - outer, 60 - inner, 60 + inner, 60 + outer}) EXPECT_TRUE(is_red(pixel(picture, u, 60))) << u;
  EXPECT_FALSE(is_red(pixel(picture, 60 + inner - 3, 60)));
  EXPECT_FALSE(is_red(pixel(picture, 60 + inner, 60 + 15)));  // the fingers are 20 mm wide
  // The box (nearer) is brighter than the floor.
  EXPECT_GT(pixel(picture, 60 + 15, 60 + 5)[0], pixel(picture, 60 + 15, 60 + 20)[0]);
  EXPECT_TRUE(is_grey(pixel(picture, 60 + 15, 60 + 20)));
}

TEST(GraspPicture, TurnsWithTheGripper) {
  const OrthographicImage image = box_image();
  Action grasp;
  grasp.primitive = Primitive::grasp_050;
  double x = 0.0, y = 0.0;
  image.image_to_world(image.point_of_pixel(99.5, 99.5), x, y);
  grasp.pose = {x, y, 0.02, 0.0};
  const RgbImage along = grasp_picture(image, grasp, 0.12, 120);
  grasp.pose.a = std::numbers::pi / 2;
  const RgbImage across = grasp_picture(image, grasp, 0.12, 120);
  // 15 mm from the centre along the picture's x axis: on the 40 mm box at yaw 0, beside it (the box is
  // 20 mm wide) after a quarter turn; along the picture's y axis the other way round.
  EXPECT_GT(pixel(along, 60 + 15, 60)[0], pixel(across, 60 + 15, 60)[0]);
  EXPECT_LT(pixel(along, 60, 60 + 15)[0], pixel(across, 60, 60 + 15)[0]);
}

TEST(GraspPicture, RefusesAShift) {
  Action shift;
  shift.primitive = Primitive::shift_x;
  try {
    grasp_picture(box_image(), shift);
    ADD_FAILURE() << "a shift was drawn as a grasp";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("shift_x"), std::string::npos) << e.what();
  }
}

TEST(GraspRate, EveryExecutedGraspReachesTheHook) {
  GraspRateConfig config;
  config.grasps = 3;
  config.max_actions = 8;
  config.episodes = 1;
  config.seed = 4;
  sim::SimConfig scene;
  scene.scene.object_set = "blocks";
  scene.scene.object_count = 4;
  scene.camera.sensor_model = false;
  int calls = 0, successes = 0;
  config.on_grasp = [&](const GraspAttempt& attempt) {
    ++calls;
    successes += attempt.outcome.reward > 0.5 ? 1 : 0;
    ASSERT_NE(attempt.image, nullptr);
    EXPECT_FALSE(attempt.image->empty());
    EXPECT_TRUE(is_grasp(attempt.action.primitive));
    EXPECT_EQ(attempt.episode_seed, 4u);
    EXPECT_FALSE(attempt.estimated_reward.has_value());  // the heuristic estimates nothing
  };
  HeuristicPolicy policy;
  const GraspRateResult result = run_grasp_rate(sim::sim_robot_factory(scene), policy, config);
  EXPECT_GT(calls, 0);
  EXPECT_EQ(calls, result.attempts());
  EXPECT_EQ(successes, result.successes());
}

}  // namespace
}  // namespace pickahead
