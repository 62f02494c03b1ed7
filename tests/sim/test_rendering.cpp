// The simulated depth camera: image geometry, depths of floor, walls and objects, colour images.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "sim_test_util.hpp"

namespace pickahead::sim {
namespace {

using namespace pickahead::sim::testing;

// Depth at world (x, y) of the pixel that contains it.
float depth_at(const OrthographicImage& image, double x, double y) {
  double u = 0.0, v = 0.0;
  image.pixel_of_point(image.world_to_image(x, y), u, v);
  return image.at(static_cast<int>(std::floor(u + 0.5)), static_cast<int>(std::floor(v + 0.5)));
}

TEST(SimRendering, ImageGeometryFollowsTheBinAndCameraConfig) {
  SimRobot robot(empty_scene_config());
  const auto& c = robot.config().camera;
  for (int bin = 0; bin < robot.bin_count(); ++bin) {
    const BinGeometry b = robot.bin(bin);
    const OrthographicImage image = robot.render_depth(bin, false);
    EXPECT_EQ(image.width(), std::lround((b.inner_size_x_m + 2 * c.margin_m) * c.pixel_density_px_per_m));
    EXPECT_EQ(image.height(), std::lround((b.inner_size_y_m + 2 * c.margin_m) * c.pixel_density_px_per_m));
    EXPECT_EQ(image.width(), 196);
    EXPECT_EQ(image.height(), 305);
    EXPECT_EQ(image.pixel_density(), 1000.0);
    EXPECT_EQ(image.camera().x, b.center_x_m);
    EXPECT_EQ(image.camera().y, b.center_y_m);
    EXPECT_EQ(image.camera().z, 0.35);
    EXPECT_EQ(image.camera().a, 0.0);
    EXPECT_EQ(image.depth_min_m(), c.depth_min_m);
    EXPECT_EQ(image.depth_max_m(), c.depth_max_m);
    const RgbImage color = robot.take_color_image(bin);
    EXPECT_EQ(color.width, image.width());
    EXPECT_EQ(color.height, image.height());
    EXPECT_EQ(color.rgb.size(), static_cast<std::size_t>(3 * image.width() * image.height()));
  }
  SimConfig fine = empty_scene_config();
  fine.camera.pixel_density_px_per_m = 2000.0;
  fine.camera.margin_m = 0.02;
  SimRobot fine_robot(fine);
  const OrthographicImage image = fine_robot.take_image(0);
  EXPECT_EQ(image.width(), 424);   // (0.172 + 0.04) * 2000
  EXPECT_EQ(image.height(), 642);  // (0.281 + 0.04) * 2000
  const RgbImage color = fine_robot.take_color_image(0);
  EXPECT_EQ(color.width, 424);
  EXPECT_EQ(color.height, 642);
}

TEST(SimRendering, FloorWallsAndCubeReadTheirHeights) {
  SimRobot robot(empty_scene_config());
  const BinGeometry b = robot.bin(0);
  std::mt19937_64 rng(4);
  const double cx = b.center_x_m + 0.03, cy = b.center_y_m - 0.05;
  robot.place_objects(0, {{make_object("block", rng), cx, cy, 0.0}});
  const OrthographicImage image = robot.render_depth(0, false);
  const double wall_top = floor_depth_m - b.wall_height_m;
  const double t = b.wall_thickness_m;
  // Floor inside the bin, away from the cube.
  EXPECT_NEAR(depth_at(image, b.center_x_m - 0.05, b.center_y_m + 0.1), floor_depth_m, 1e-6);
  EXPECT_NEAR(depth_at(image, b.center_x_m, b.center_y_m), floor_depth_m, 1e-6);
  // The middle of each wall's top.
  EXPECT_NEAR(depth_at(image, b.center_x_m - b.inner_size_x_m / 2 - t / 2, 0.0), wall_top, 1e-4);
  EXPECT_NEAR(depth_at(image, b.center_x_m + b.inner_size_x_m / 2 + t / 2, 0.0), wall_top, 1e-4);
  EXPECT_NEAR(depth_at(image, b.center_x_m, b.center_y_m - b.inner_size_y_m / 2 - t / 2), wall_top, 1e-4);
  EXPECT_NEAR(depth_at(image, b.center_x_m, b.center_y_m + b.inner_size_y_m / 2 + t / 2), wall_top, 1e-4);
  // The table outside the walls, within the margin (the margin is 12 mm, the walls 10 mm).
  EXPECT_NEAR(image.at(0, image.height() / 2), floor_depth_m, 1e-6);
  EXPECT_NEAR(image.at(image.width() / 2, 0), floor_depth_m, 1e-6);
  // The cube top, and its footprint: 25 x 25 pixels at 1 mm.
  const ObjectState cube = robot.objects().at(0);
  EXPECT_NEAR(depth_at(image, cube.x, cube.y), floor_depth_m - cube_size_m, 0.001);
  EXPECT_NEAR(depth_at(image, cube.x + 0.01, cube.y - 0.01), floor_depth_m - cube_size_m, 0.001);
  const auto on_cube = std::count_if(image.data().begin(), image.data().end(),
                                     [](float d) { return std::abs(d - (floor_depth_m - cube_size_m)) < 0.001; });
  EXPECT_NEAR(static_cast<double>(on_cube), 625.0, 60.0);
  // Every pixel is floor, a wall top or the cube: nothing else (in particular no gripper) is seen.
  for (const float d : image.data()) {
    const bool known = std::abs(d - floor_depth_m) < 1e-4 || std::abs(d - wall_top) < 1e-4 ||
                       std::abs(d - (floor_depth_m - cube_size_m)) < 0.001;
    ASSERT_TRUE(known) << "unexpected depth " << d;
  }
  // The image of bin 1 shows an empty bin.
  const OrthographicImage other = robot.render_depth(1, false);
  EXPECT_NEAR(*std::max_element(other.data().begin(), other.data().end()), floor_depth_m, 1e-6);
  EXPECT_EQ(std::count_if(other.data().begin(), other.data().end(),
                          [&](float d) { return std::abs(d - floor_depth_m) > 1e-4 && std::abs(d - wall_top) > 1e-4; }),
            0);
}

TEST(SimRendering, GripperIsNotRendered) {
  // A single wide bin (1 m along y) seen with a 10 cm margin and from 0.5 m: the view reaches y = 0.6 m,
  // where the gripper waits between actions (finger tips at 0.3 m, palm up to 0.44 m). Were the gripper
  // rendered, the view would show its palm at 0.06 m depth, or its fingers.
  SimConfig config = empty_scene_config();
  config.scene.bin_count = 1;
  config.scene.bin_inner_size_y_m = 1.0;
  config.camera.margin_m = 0.1;
  config.camera.height_above_floor_m = 0.5;
  config.camera.depth_min_m = 0.01;
  config.camera.depth_max_m = 0.6;
  SimRobot robot(config);
  const BinGeometry b = robot.bin(0);
  std::mt19937_64 rng(8);
  robot.place_objects(0, {{make_object("block", rng), b.center_x_m, b.center_y_m, 0.0}});
  const ObjectState cube = robot.objects().at(0);
  // One grasp so that the gripper has moved and come back to where it waits.
  const Outcome outcome = robot.execute(action_at(robot, 0, cube.x, cube.y + 0.1, 0.0, Primitive::grasp_050));
  EXPECT_FALSE(outcome.refused_collision);
  const OrthographicImage image = robot.take_image(0);
  ASSERT_EQ(image.height(), 1200);
  const double floor = 0.5, wall_top = 0.5 - b.wall_height_m, cube_top = 0.5 - cube_size_m;
  for (int v = 0; v < image.height(); ++v) {
    for (int u = 0; u < image.width(); ++u) {
      const float d = image.at(u, v);
      const bool known = std::abs(d - floor) < 1e-4 || std::abs(d - wall_top) < 1e-4 || std::abs(d - cube_top) < 0.001;
      ASSERT_TRUE(known) << "depth " << d << " at pixel (" << u << ", " << v << ")";
    }
  }
}

TEST(SimRendering, SensorModelAddsNoiseAndDropsEdgePixels) {
  SimConfig config = empty_scene_config();
  config.camera.sensor_model = true;
  SimRobot robot(config);
  const BinGeometry b = robot.bin(0);
  std::mt19937_64 rng(6);
  robot.place_objects(0, {{make_object("block", rng), b.center_x_m, b.center_y_m, 0.0}});
  const OrthographicImage clean = robot.render_depth(0, false);
  const OrthographicImage noisy = robot.take_image(0);
  ASSERT_EQ(clean.data().size(), noisy.data().size());
  int missing = 0, changed = 0;
  double sum_sq = 0.0;
  int measured = 0;
  for (std::size_t i = 0; i < clean.data().size(); ++i) {
    if (noisy.data()[i] == 0.0f) {
      ++missing;
      continue;
    }
    const double e = noisy.data()[i] - clean.data()[i];
    changed += e != 0.0;
    sum_sq += e * e;
    ++measured;
  }
  // Edges: the cube's outline (~100 px) and the walls' inner and outer outlines (~4 x 2 x 300 px),
  // each pixel on both sides of an edge, half of them dropped.
  EXPECT_GT(missing, 300);
  EXPECT_LT(missing, 4000);
  EXPECT_GT(changed, measured * 9 / 10);
  EXPECT_NEAR(std::sqrt(sum_sq / measured), config.camera.depth_noise_m, 0.0002);
  // Ground truth is unaffected by the sensor model setting (take_image lets the world settle first, which
  // may move resting objects by a fraction of a millimetre).
  const OrthographicImage again = robot.render_depth(0, false);
  int differ = 0;
  for (std::size_t i = 0; i < clean.data().size(); ++i) differ += std::abs(again.data()[i] - clean.data()[i]) > 5e-4f;
  EXPECT_LT(differ, 30);
}

}  // namespace
}  // namespace pickahead::sim
