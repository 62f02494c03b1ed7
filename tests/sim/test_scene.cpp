// Scenes: random piles, determinism, configuration errors.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iterator>
#include <ostream>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim_test_util.hpp"
#include "config_schema_checks.hpp"

namespace pickahead::sim {
namespace {

using namespace pickahead::sim::testing;
using nlohmann::json;

struct PileCase {
  std::string set;
  int count;
  std::uint64_t seed;
};

void PrintTo(const PileCase& c, std::ostream* os) { *os << c.count << " " << c.set << ", seed " << c.seed; }

class SimPile : public ::testing::TestWithParam<PileCase> {};

TEST_P(SimPile, SettlesInsideBinZero) {
  const PileCase& c = GetParam();
  SimConfig config;
  config.scene.object_set = c.set;
  config.scene.object_count = c.count;
  config.seed = c.seed;
  SimRobot robot(config);
  const auto objects = robot.objects();
  ASSERT_EQ(static_cast<int>(objects.size()), c.count);
  for (const auto& o : objects) {
    EXPECT_EQ(o.bin, 0) << describe(o);
    EXPECT_LT(o.z, 0.15) << describe(o);
    EXPECT_GT(o.z, 0.0) << describe(o);
  }
  EXPECT_EQ(robot.objects_in_bin(0), c.count);
  EXPECT_EQ(robot.objects_in_bin(1), 0);
  // Settled: taking an image (which lets the world settle first) barely moves anything.
  robot.take_image(0);
  const auto later = robot.objects();
  double moved = 0.0;
  for (std::size_t i = 0; i < objects.size(); ++i) moved = std::max(moved, distance_xy(objects[i], later[i]));
  EXPECT_LT(moved, 0.003);
  // A few grasps at object centres: objects stay in the bins (lost ones are put back, and counted).
  for (int k = 0; k < 4; ++k) {
    const auto now = robot.objects();
    const auto& target = now[static_cast<std::size_t>(k * 5 % c.count)];
    if (target.bin != 0) continue;
    robot.execute(action_at(robot, 0, target.x, target.y, target.yaw, Primitive::grasp_050));
  }
  EXPECT_LE(robot.statistics().objects_lost, 1);
  EXPECT_LE(robot.statistics().physics_resets, 1);
  for (const auto& o : robot.objects()) EXPECT_GE(o.bin, 0) << describe(o);
}

INSTANTIATE_TEST_SUITE_P(Sets, SimPile,
                         ::testing::Values(PileCase{"blocks", 40, 1}, PileCase{"mixed", 25, 2},
                                           PileCase{"novel", 25, 3}),
                         [](const auto& info) { return info.param.set; });

SimConfig determinism_config(std::uint64_t seed) {
  SimConfig config;
  config.scene.object_set = "mixed";
  config.scene.object_count = 15;
  config.seed = seed;
  config.camera.sensor_model = true;
  return config;
}

bool same_bits(const OrthographicImage& a, const OrthographicImage& b) {
  return a.width() == b.width() && a.height() == b.height() &&
         std::memcmp(a.data().data(), b.data().data(), a.data().size() * sizeof(float)) == 0;
}

TEST(SimDeterminism, SameConfigGivesSameImagesAndOutcomes) {
  SimRobot first(determinism_config(7));
  SimRobot second(determinism_config(7));
  EXPECT_TRUE(same_bits(first.render_depth(0, false), second.render_depth(0, false)));
  const OrthographicImage noisy = first.take_image(0);
  EXPECT_TRUE(same_bits(noisy, second.take_image(0)));
  EXPECT_FALSE(same_bits(noisy, first.render_depth(0, false))) << "the sensor model changes the image";

  const Primitive primitives[5] = {Primitive::grasp_050, Primitive::shift_x, Primitive::grasp_070,
                                   Primitive::shift_y, Primitive::grasp_086};
  for (int k = 0; k < 5; ++k) {
    // An action on the k-th object in bin 0, with the height from each robot's own image.
    const auto objects = first.objects();
    std::vector<ObjectState> in_bin;
    std::copy_if(objects.begin(), objects.end(), std::back_inserter(in_bin), [](const auto& o) { return o.bin == 0; });
    ASSERT_FALSE(in_bin.empty());
    const auto& o = in_bin[static_cast<std::size_t>(k) % in_bin.size()];
    const OrthographicImage image_first = first.take_image(0), image_second = second.take_image(0);
    ASSERT_TRUE(same_bits(image_first, image_second)) << "action " << k;
    Action action;
    action.primitive = primitives[k];
    const double back = is_shift(action.primitive) ? 0.03 : 0.0;
    action.pose = {o.x - back * std::cos(o.yaw), o.y - back * std::sin(o.yaw), 0.0, o.yaw};
    action.pose.z = action_height(image_first, action.pose.x, action.pose.y, action.pose.a, action.primitive);
    const Outcome a = first.execute(action), b = second.execute(action);
    EXPECT_EQ(a.reward, b.reward) << "action " << k;
    EXPECT_EQ(a.refused_collision, b.refused_collision) << "action " << k;
    EXPECT_EQ(a.final_opening_m, b.final_opening_m) << "action " << k;
    EXPECT_EQ(a.objects_moved_to_other_bin, b.objects_moved_to_other_bin) << "action " << k;
    EXPECT_EQ(a.objects_lost, b.objects_lost) << "action " << k;
    EXPECT_EQ(a.physics_reset, b.physics_reset) << "action " << k;
    EXPECT_EQ(a.robot_time_s, b.robot_time_s) << "action " << k;
    const auto after_first = first.objects(), after_second = second.objects();
    ASSERT_EQ(after_first.size(), after_second.size());
    for (std::size_t i = 0; i < after_first.size(); ++i) {
      EXPECT_EQ(after_first[i].x, after_second[i].x) << "action " << k << " object " << i;
      EXPECT_EQ(after_first[i].y, after_second[i].y) << "action " << k << " object " << i;
      EXPECT_EQ(after_first[i].z, after_second[i].z) << "action " << k << " object " << i;
      EXPECT_EQ(after_first[i].yaw, after_second[i].yaw) << "action " << k << " object " << i;
    }
  }
  EXPECT_EQ(first.robot_time_s(), second.robot_time_s());
  EXPECT_EQ(first.statistics().physics_steps, second.statistics().physics_steps);
  EXPECT_TRUE(same_bits(first.take_image(1), second.take_image(1)));
}

TEST(SimDeterminism, DifferentSeedGivesDifferentScene) {
  SimRobot seven(determinism_config(7));
  SimRobot eight(determinism_config(8));
  EXPECT_FALSE(same_bits(seven.render_depth(0, false), eight.render_depth(0, false)));
  const auto a = seven.objects(), b = eight.objects();
  ASSERT_EQ(a.size(), b.size());
  bool differ = false;
  for (std::size_t i = 0; i < a.size(); ++i) differ = differ || a[i].family != b[i].family || a[i].x != b[i].x;
  EXPECT_TRUE(differ);
}

// The ConfigError message of SimConfig::from_json, "" when it succeeds.
std::string config_error(const char* text) {
  try {
    SimConfig::from_json(json::parse(text));
  } catch (const ConfigError& error) {
    return error.what();
  }
  return "";
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

TEST(SimConfigJson, BadFieldsAreNamed) {
  std::string m = config_error(R"({"camera": {"pixel_densty": 3}})");
  EXPECT_TRUE(contains(m, "camera.pixel_densty")) << m;
  m = config_error(R"({"scene": {"object_count": -1}})");
  EXPECT_TRUE(contains(m, "scene.object_count")) << m;
  m = config_error(R"({"physics": {"cone": "round"}})");
  EXPECT_TRUE(contains(m, "physics.cone")) << m;
  EXPECT_TRUE(contains(m, "round")) << m;
  m = config_error(R"({"physics": {"max_object_angular_speed_rad_per_s": 0.5}})");
  EXPECT_TRUE(contains(m, "physics.max_object_angular_speed_rad_per_s = 0.5 is outside")) << m;
  m = config_error(R"({"physics": {"solver": "Jacobi"}})");
  EXPECT_TRUE(contains(m, "physics.solver")) << m;
  m = config_error(R"({"camera": {"pixel_density_px_per_m": "high"}})");
  EXPECT_TRUE(contains(m, "camera.pixel_density_px_per_m must be a number")) << m;
  m = config_error(R"({"camera": {"pixel_density_px_per_m": 3}})");
  EXPECT_TRUE(contains(m, "camera.pixel_density_px_per_m = 3 is outside")) << m;
  m = config_error(R"({"camera": {"depth_min_m": 0.5, "depth_max_m": 0.4}})");
  EXPECT_TRUE(contains(m, "camera.depth_min_m")) << m;
  m = config_error(R"({"scene": {"object_set": "fruit"}})");
  EXPECT_TRUE(contains(m, "scene.object_set")) << m;
  EXPECT_TRUE(contains(m, "fruit")) << m;
  m = config_error(R"({"scene": {"bin_wall_height_m": 0.15}})");  // the lift no longer clears the walls
  EXPECT_TRUE(contains(m, "physics.lift_height_m")) << m;
  m = config_error(R"({"physics": {"held_acceleration_m_per_s2": 0}})");
  EXPECT_TRUE(contains(m, "physics.held_acceleration_m_per_s2 = 0 is outside")) << m;
  m = config_error(R"({"time": {"grasp_s": -2}})");
  EXPECT_TRUE(contains(m, "time.grasp_s")) << m;
  m = config_error(R"({"seed": 1.5})");
  EXPECT_TRUE(contains(m, "seed must be an integer")) << m;
  m = config_error(R"({"sede": 1})");
  EXPECT_TRUE(contains(m, "unknown config field sede")) << m;
  m = config_error(R"({"physics": {"friction": 1}})");
  EXPECT_TRUE(contains(m, "unknown config field physics.friction")) << m;
}

TEST(SimConfigJson, ReadsFieldsAndKeepsDefaults) {
  const SimConfig c = SimConfig::from_json(json::parse(
      R"({"scene": {"object_set": "novel", "object_count": 12}, "camera": {"sensor_model": true},
          "physics": {"max_object_angular_speed_rad_per_s": 50}, "time": {"image_s": 1.0}, "seed": 99})"));
  EXPECT_EQ(c.scene.object_set, "novel");
  EXPECT_EQ(c.scene.object_count, 12);
  EXPECT_TRUE(c.camera.sensor_model);
  EXPECT_EQ(c.physics.max_object_angular_speed_rad_per_s, 50.0);
  EXPECT_EQ(c.time.image_s, 1.0);
  EXPECT_EQ(c.time.grasp_s, RobotTimeModel{}.grasp_s);
  EXPECT_EQ(c.seed, 99u);
  const SimConfig defaults = SimConfig::from_json(json::object());
  EXPECT_EQ(defaults.scene.object_count, SimConfig{}.scene.object_count);
  EXPECT_EQ(defaults.camera.pixel_density_px_per_m, SimConfig{}.camera.pixel_density_px_per_m);
  EXPECT_EQ(defaults.physics.cone, SimConfig{}.physics.cone);
}

TEST(SimConfigJson, ConstructorValidatesToo) {
  SimConfig config = empty_scene_config();
  config.physics.cone = "round";
  EXPECT_THROW(SimRobot{config}, ConfigError);
  config = empty_scene_config();
  config.scene.object_set = "fruit";
  EXPECT_THROW(SimRobot{config}, ConfigError);
}

TEST(SimScene, TooManyObjectsAreRefused) {
  SimConfig config;
  config.scene.object_set = "mixed";
  config.scene.object_count = 400;
  try {
    SimRobot robot(config);
    FAIL() << "400 mixed objects were accepted";
  } catch (const ConfigError& error) {
    FAIL() << "a full bin is not a config error: " << error.what();
  } catch (const std::invalid_argument& error) {
    EXPECT_TRUE(contains(error.what(), "cannot hold 400 objects")) << error.what();
  }
}

TEST(SimScene, PlacementsOutsideTheBinAndBadActionsAreRefused) {
  SimRobot robot(empty_scene_config());
  const BinGeometry b = robot.bin(0);
  std::mt19937_64 rng(1);
  EXPECT_THROW(robot.place_objects(0, {{make_object("block", rng), b.center_x_m + 0.2, 0.0, 0.0}}),
               std::invalid_argument);
  EXPECT_THROW(robot.bin(2), std::out_of_range);
  EXPECT_THROW(robot.bin(-1), std::out_of_range);
  Action action;
  action.bin = 2;
  EXPECT_THROW(robot.execute(action), std::invalid_argument);
  action.bin = 0;
  action.pose = {b.center_x_m, 0.0, std::nan(""), 0.0};
  EXPECT_THROW(robot.execute(action), std::invalid_argument);
  EXPECT_EQ(robot.robot_time_s(), 0.0);
  EXPECT_THROW(make_object("banana", rng), std::invalid_argument);
}

TEST(SimScene, BinLayout) {
  SimRobot robot(empty_scene_config());
  ASSERT_EQ(robot.bin_count(), 2);
  const BinGeometry b0 = robot.bin(0), b1 = robot.bin(1);
  EXPECT_LT(b0.center_x_m, 0.0);  // bin 0 at negative x
  EXPECT_GT(b1.center_x_m, 0.0);
  EXPECT_NEAR(b1.center_x_m - b0.center_x_m, 0.172 + 2 * 0.01 + 0.03, 1e-12);
  EXPECT_EQ(b0.inner_size_x_m, 0.172);
  EXPECT_EQ(b0.inner_size_y_m, 0.281);
  EXPECT_EQ(b0.wall_height_m, 0.068);
}

}  // namespace
TEST(SimConfigJson, SchemaReadsBackAndChecksEveryBound) {
  pickahead::test::expect_consistent_schema(SimConfig::schema(), SimConfig{}, "sim");
  EXPECT_EQ(SimConfig::from_json(SimConfig{}.to_json()).to_json(), SimConfig{}.to_json());
  // The bin's size has its defaults in one place, BinGeometry.
  EXPECT_EQ(SceneConfig{}.bin_inner_size_x_m, BinGeometry{}.inner_size_x_m);
  EXPECT_EQ(SceneConfig{}.bin_wall_height_m, BinGeometry{}.wall_height_m);
}

}  // namespace pickahead::sim
