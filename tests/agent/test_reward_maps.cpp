#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <random>
#include <set>

#include "pickahead/agent/learned_policy.hpp"
#include "pickahead/agent/reward_maps.hpp"
#include "pickahead/models/manipulation_model.hpp"
#include "pickahead/models/model_input.hpp"
#include "pickahead/robot/gripper.hpp"

namespace pickahead {
namespace {

// A synthetic bin image at 1000 px/m (196 x 305 px: the inner area plus a 12 mm margin): floor, a few
// boxes, and some missing pixels.
struct Block {
  double x, y, half_x, half_y, height, yaw;
};

OrthographicImage bin_image(const BinGeometry& bin, const std::vector<Block>& blocks, double camera_yaw = 0.0) {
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

BinGeometry test_bin() {
  BinGeometry bin;
  bin.center_x_m = -0.1;
  bin.center_y_m = 0.05;
  return bin;
}

std::vector<Block> test_blocks(const BinGeometry& bin) {
  const double x = bin.center_x_m, y = bin.center_y_m;
  return {{x - 0.03, y + 0.05, 0.0125, 0.0125, 0.025, 0.3},
          {x + 0.04, y - 0.06, 0.02, 0.035, 0.04, -0.5},
          {x + 0.00, y - 0.01, 0.0125, 0.0125, 0.05, 1.0},
          {x - 0.05, y - 0.10, 0.03, 0.01, 0.015, 0.0}};
}

// A network with non-trivial BatchNorm statistics and sharper heads, so that the maps vary.
ManipulationModelHandle test_model(const ManipulationModelConfig& config, std::uint64_t seed) {
  auto handle = ManipulationModelHandle::create(config, seed);
  auto& model = torch_module(handle);
  torch::NoGradGuard no_grad;
  for (auto& module : model->modules(false)) {
    if (auto* bn = module->as<torch::nn::BatchNorm2dImpl>()) {
      bn->running_mean.uniform_(-0.1, 0.1);
      bn->running_var.uniform_(0.2, 1.0);
      bn->weight.uniform_(0.8, 1.6);
      bn->bias.uniform_(-0.3, 0.3);
    }
  }
  for (auto& p : model->named_parameters()) {
    if (p.key().find("head") != std::string::npos) p.value().mul_(4.0);
  }
  return handle;
}

TEST(RewardMaps, GeometryAndAngles) {
  const RewardMapConfig config;
  const auto angles = reward_map_angles(config);
  ASSERT_EQ(angles.size(), 16u);
  EXPECT_DOUBLE_EQ(angles.front(), -1.484);
  EXPECT_DOUBLE_EQ(angles.back(), 1.484);
  EXPECT_NEAR(angles[1] - angles[0], 2 * 1.484 / 15, 1e-12);
  RewardMapConfig one = config;
  one.rotations = 1;
  EXPECT_EQ(reward_map_angles(one), std::vector<double>{0.0});

  const BinGeometry bin = test_bin();
  const OrthographicImage image = bin_image(bin, {});
  const auto g = reward_map_geometry(image, ManipulationModelConfig{}, config);
  EXPECT_DOUBLE_EQ(g.spacing_m, 0.00625);
  EXPECT_EQ(g.canvas_px, 2 * (g.cols - 1) + 32);
  // Every centre inside the image at every rotation is covered.
  for (int r = 0; r < g.rotations(); ++r) {
    for (const auto& [u, v] : std::vector<std::pair<double, double>>{{0, 0}, {195, 0}, {0, 304}, {195, 304}}) {
      const ImagePoint p = image.point_of_pixel(u, v);
      const double c = std::cos(g.angles[r]), s = std::sin(g.angles[r]);
      const double dx = p.x * c - p.y * s, dy = p.x * s + p.y * c;  // window-frame offset
      EXPECT_LE(std::abs(dx), 0.5 * (g.cols - 1) * g.spacing_m + 1e-9);
      EXPECT_LE(std::abs(dy), 0.5 * (g.rows - 1) * g.spacing_m + 1e-9);
    }
  }
  std::printf("[ geometry ] 196 x 305 px at 1000 px/m: %d rotations of %d x %d cells, canvas %d px\n", g.rotations(),
              g.rows, g.cols, g.canvas_px);

  // The map centre cell of a map with odd size is the image centre, i.e. the camera axis.
  const Pose centre = g.pose(image, 3, (g.rows - 1) / 2, (g.cols - 1) / 2);
  if (g.rows % 2 == 1) {
    EXPECT_NEAR(centre.x, bin.center_x_m, 1e-12);
    EXPECT_NEAR(centre.y, bin.center_y_m, 1e-12);
  }
  EXPECT_DOUBLE_EQ(centre.a, g.angles[3]);
  // One cell to the right along the window x axis is one spacing along the gripper's x axis in the world
  // (the image y axis points along world -y).
  const Pose right = g.pose(image, 3, 10, 11);
  const Pose left = g.pose(image, 3, 10, 10);
  EXPECT_NEAR(right.x - left.x, g.spacing_m * std::cos(right.a), 1e-12);
  EXPECT_NEAR(right.y - left.y, g.spacing_m * std::sin(right.a), 1e-12);
}

// The required equivalence: map value == M on the explicitly cropped window at the mapped pose.
TEST(RewardMaps, MapEqualsModelOnCroppedWindows) {
  const BinGeometry bin = test_bin();
  std::mt19937_64 rng(21);
  for (const double camera_yaw : {0.0, 0.4}) {
    const OrthographicImage image = bin_image(bin, test_blocks(bin), camera_yaw);
    const auto model = test_model(ManipulationModelConfig{}, 22);
    RewardMapConfig config;
    config.outside_depth_m = camera_yaw > 0 ? 0.35 : 0.0;  // both ways of filling outside the image
    const RewardMaps maps = compute_reward_maps(model, image, config);
    const auto& g = maps.geometry;
    ASSERT_EQ(maps.rewards.size(), static_cast<std::size_t>(g.rotations()) * 6 * g.rows * g.cols);
    ASSERT_EQ(maps.types.size(), static_cast<std::size_t>(g.rotations()) * 3 * g.rows * g.cols);

    constexpr int samples = 48;
    std::uniform_int_distribution<int> rotation(0, g.rotations() - 1), row(0, g.rows - 1), col(0, g.cols - 1),
        primitive(0, primitive_count - 1);
    std::vector<MapIndex> indices;
    std::vector<float> windows;
    for (int k = 0; k < samples; ++k) {
      MapIndex index{rotation(rng), primitive_from_index(primitive(rng)), row(rng), col(rng)};
      if (k < 4) {  // the corners of the map as well
        index.v = (k & 1) ? g.rows - 1 : 0;
        index.u = (k & 2) ? g.cols - 1 : 0;
      }
      indices.push_back(index);
      // The training-side crop at the mapped world pose: crop_window, side 0.10 m, 32 px.
      const auto w = action_window(image, g.pose(image, index.rotation, index.v, index.u), model.config(),
                                   static_cast<float>(config.outside_depth_m));
      windows.insert(windows.end(), w.begin(), w.end());
    }
    const WindowPrediction direct = model.predict_windows(windows);
    float low = 1.0f, high = 0.0f;
    for (int k = 0; k < samples; ++k) {
      const MapIndex& i = indices[static_cast<std::size_t>(k)];
      EXPECT_NEAR(maps.reward(i), direct.reward(k, i.primitive), 1e-4)
          << "r " << i.rotation << " p " << index_of(i.primitive) << " v " << i.v << " u " << i.u;
      for (int t = 0; t < manipulation_type_count; ++t) {
        EXPECT_NEAR(maps.type_probability(i.rotation, static_cast<GraspType>(t), i.v, i.u),
                    direct.type_probability(k, static_cast<GraspType>(t)), 1e-4);
      }
      low = std::min(low, maps.reward(i));
      high = std::max(high, maps.reward(i));

      // The cell's world pose is where the window is centred, and the action's z is the height rule's.
      const Pose pose = g.pose(image, i.rotation, i.v, i.u);
      const ImagePoint back = image.world_to_image(pose.x, pose.y);
      const WindowPose window = g.window_pose(i.rotation, i.v, i.u);
      EXPECT_NEAR(back.x, window.center.x, 1e-12);
      EXPECT_NEAR(back.y, window.center.y, 1e-12);
      EXPECT_DOUBLE_EQ(pose.a, camera_yaw + window.a);
      const Action action = map_action(g, image, i, 1);
      EXPECT_EQ(action.primitive, i.primitive);
      EXPECT_EQ(action.bin, 1);
      EXPECT_DOUBLE_EQ(action.pose.z, action_height(image, pose.x, pose.y, pose.a, i.primitive));
    }
    EXPECT_GT(high - low, 0.05) << "the test network's outputs barely vary; the comparison would be weak";
  }
}

TEST(RewardMaps, Timing) {
  // Not an assertion: the speed of the maps for the report (16 rotations, 196 x 305 px at 1000 px/m).
  const BinGeometry bin = test_bin();
  const OrthographicImage image = bin_image(bin, test_blocks(bin));
  struct Case {
    const char* name;
    ManipulationModelConfig model;
    double region_side_m;
  };
  const std::vector<Case> cases = {{"default widths, whole image", ManipulationModelConfig{}, 0.0},
                                   {"default widths, 0.244 m region (the original's)", ManipulationModelConfig{}, 0.244},
                                   {"default widths, 0.15 m region", ManipulationModelConfig{}, 0.15},
                                   {"tiny widths, whole image", ManipulationModelConfig::tiny(), 0.0}};
  for (const auto& c : cases) {
    const auto model = ManipulationModelHandle::create(c.model, 1);
    RewardMapConfig config;
    config.region_side_m = c.region_side_m;
    RewardMaps best;
    best.timing.total_ms = 1e30;
    for (int repetition = 0; repetition < 4; ++repetition) {
      RewardMaps maps = compute_reward_maps(model, image, config);
      if (repetition > 0 && maps.timing.total_ms < best.timing.total_ms) best = std::move(maps);
    }
    const auto& g = best.geometry;
    std::printf("[ timing ] reward maps, %s: %d x %d x %d cells from %d px canvases: total %.1f ms (resample %.1f, "
                "forward %.1f, output %.1f)\n",
                c.name, g.rotations(), g.rows, g.cols, g.canvas_px, best.timing.total_ms, best.timing.resample_ms,
                best.timing.forward_ms, best.timing.output_ms);
  }
}

// ---- Policies on hand-made maps ----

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

bool same_index(const MapIndex& a, const MapIndex& b) {
  return a.rotation == b.rotation && a.primitive == b.primitive && a.v == b.v && a.u == b.u;
}

TEST(LearnedPolicies, GreedyChoosesTheArgmaxAndSkipsWallsAndOutside) {
  HandMade h;
  const MapIndex best = h.central(5, Primitive::grasp_050, 3, -2);
  h.reward(best) = 0.9f;
  h.reward(h.central(2, Primitive::grasp_086, -4, 1)) = 0.85f;
  // Higher, but the fingers would hit a wall / the centre is outside the bin.
  const MapIndex wall = h.at_wall(8, Primitive::grasp_086);
  h.reward(wall) = 0.99f;
  h.reward({0, Primitive::grasp_025, 0, 0}) = 0.98f;  // the map corner is outside the bin
  LearnedPolicyConfig config;
  const auto decision = h.choose(config);
  ASSERT_TRUE(decision.has_value());
  EXPECT_TRUE(same_index(decision->index, best));
  EXPECT_FLOAT_EQ(static_cast<float>(decision->estimated_reward), 0.9f);
  EXPECT_FALSE(decision->explored);
  const Pose pose = h.maps.geometry.pose(h.image, best.rotation, best.v, best.u);
  EXPECT_DOUBLE_EQ(decision->action.pose.x, pose.x);
  EXPECT_DOUBLE_EQ(decision->action.pose.y, pose.y);
  EXPECT_DOUBLE_EQ(decision->action.pose.a, pose.a);
  EXPECT_DOUBLE_EQ(decision->action.pose.z, action_height(h.image, pose.x, pose.y, pose.a, best.primitive));
  EXPECT_EQ(decision->action.primitive, Primitive::grasp_050);
  EXPECT_FALSE(fingers_hit_wall(decision->action, h.bin));
}

// A lone peak loses against a broad plateau once grasps score their neighbourhood; the decision still
// reports the chosen cell's own reward, and the shift threshold compares that reward.
TEST(LearnedPolicies, NeighbourhoodScoresPreferBroadOptima) {
  HandMade h;
  const MapIndex peak = h.central(3, Primitive::grasp_070, -5, 4);
  h.reward(peak) = 0.97f;
  const MapIndex plateau = h.central(9, Primitive::grasp_050, 4, -3);
  for (int dv = -1; dv <= 1; ++dv) {
    for (int du = -1; du <= 1; ++du) h.reward(h.central(9, Primitive::grasp_050, 4 + dv, -3 + du)) = 0.8f;
  }
  h.reward(plateau) = 0.9f;
  LearnedPolicyConfig config;
  EXPECT_TRUE(same_index(h.choose(config)->index, peak));
  config.grasp_neighbourhood_cells = 1;
  for (const NeighbourhoodStatistic value : {NeighbourhoodStatistic::mean, NeighbourhoodStatistic::min}) {
    config.grasp_neighbourhood_statistic = value;
    const std::string statistic = to_string(value);
    const auto decision = h.choose(config);
    ASSERT_TRUE(decision.has_value());
    EXPECT_TRUE(same_index(decision->index, plateau)) << statistic;
    EXPECT_FLOAT_EQ(static_cast<float>(decision->estimated_reward), 0.9f) << statistic;
    EXPECT_TRUE(is_grasp(decision->action.primitive)) << statistic << ": the 0.9 reward is above the shift threshold";
  }
  nlohmann::json bad = {{"grasp_neighbourhood_statistic", "median"}};
  ConfigReader reader(bad, "policy");
  try {
    config.read(reader);
    ADD_FAILURE() << "an unknown statistic was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("grasp_neighbourhood_statistic"), std::string::npos) << e.what();
  }
}

// A failed grasp is not chosen again: neither its cell nor a neighbour within the radius at a yaw within
// the angle (modulo a half turn). Other primitives at the same place, other bins, and cells just outside
// the radius stay valid.
TEST(LearnedPolicies, FailedGraspsAreNotRepeated) {
  HandMade h;
  const MapIndex best = h.central(5, Primitive::grasp_050, 3, -2);
  const MapIndex neighbour = h.central(5, Primitive::grasp_050, 3, -1);  // 6.25 mm away
  const MapIndex far = h.central(5, Primitive::grasp_050, 3, 0);         // 12.5 mm away
  const MapIndex other_primitive = h.central(5, Primitive::grasp_070, 3, -2);
  h.reward(best) = 0.95f;
  h.reward(neighbour) = 0.94f;
  h.reward(other_primitive) = 0.93f;
  h.reward(far) = 0.92f;
  LearnedPolicyConfig config;
  const auto first = h.choose(config);
  ASSERT_TRUE(first.has_value());
  ASSERT_TRUE(same_index(first->index, best));

  std::vector<Action> failed = {first->action};
  const auto second = h.choose(config, 1, failed);
  ASSERT_TRUE(second.has_value());
  EXPECT_TRUE(same_index(second->index, other_primitive)) << "rotation " << second->index.rotation << " v "
                                                          << second->index.v << " u " << second->index.u;
  // The same failure turned by a half turn is the same grasp; in another bin it is another grasp.
  failed.front().pose.a += std::numbers::pi;
  EXPECT_TRUE(same_index(h.choose(config, 1, failed)->index, other_primitive));
  failed.front().bin = 1;
  EXPECT_TRUE(same_index(h.choose(config, 1, failed)->index, best));

  failed = {first->action, second->action};
  EXPECT_TRUE(same_index(h.choose(config, 1, failed)->index, far));
  config.failed_grasp_radius_m = 0.0;  // off
  EXPECT_TRUE(same_index(h.choose(config, 1, failed)->index, best));

  config = {};
  Action turned = first->action;
  turned.pose.a += config.failed_grasp_angle_rad + 0.05;
  EXPECT_FALSE(repeats_failed_grasp(first->action, {turned}, config));
  turned.pose.a = first->action.pose.a + config.failed_grasp_angle_rad - 0.05;
  EXPECT_TRUE(repeats_failed_grasp(first->action, {turned}, config));
}

// LearnedPolicy remembers failures per bin, forgets them at a success or a shift there, and keeps the
// most recent remembered_failures.
// A cheap learned-policy config that always grasps (never shifts, never calls the bin empty).
LearnedPolicyConfig always_grasping_config() {
  LearnedPolicyConfig config;
  config.maps.rotations = 4;
  config.empty_below_reward = 0.0;
  config.shift_below_grasp_reward = 0.0;
  return config;
}

TEST(LearnedPolicies, PolicyRemembersFailuresUntilTheSceneChanges) {
  const BinGeometry bin = test_bin();
  const OrthographicImage image = bin_image(bin, test_blocks(bin));
  LearnedPolicyConfig config = always_grasping_config();
  LearnedPolicy policy(ManipulationModelHandle::create(ManipulationModelConfig::tiny(), 3), config);
  std::mt19937_64 rng(4);
  Outcome failure;
  Outcome success;
  success.reward = 1.0;
  std::vector<Action> chosen;
  for (int k = 0; k < 3; ++k) {
    const auto action = policy.choose(image, bin, 0, rng);
    ASSERT_TRUE(action.has_value());
    for (const Action& before : chosen) {
      EXPECT_FALSE(repeats_failed_grasp(*action, {before}, config)) << "grasp " << k << " repeats a failure";
    }
    chosen.push_back(*action);
    policy.observe(*action, failure);
  }
  // A success in the other bin changes nothing here; one in this bin forgets.
  Action elsewhere = chosen.front();
  elsewhere.bin = 1;
  policy.observe(elsewhere, success);
  const auto still = policy.choose(image, bin, 0, rng);
  ASSERT_TRUE(still.has_value());
  EXPECT_FALSE(repeats_failed_grasp(*still, chosen, config));
  policy.observe(chosen.back(), success);
  const auto again = policy.choose(image, bin, 0, rng);
  ASSERT_TRUE(again.has_value());
  EXPECT_TRUE(repeats_failed_grasp(*again, {chosen.front()}, config)) << "the best grasp is chosen again";

  // A new scene forgets everything.
  const auto first_again = policy.choose(image, bin, 0, rng);
  for (const Action& a : chosen) policy.observe(a, failure);
  policy.reset();
  const auto after_reset = policy.choose(image, bin, 0, rng);
  ASSERT_TRUE(after_reset.has_value());
  EXPECT_TRUE(repeats_failed_grasp(*after_reset, {*first_again}, config));

  // Only the most recent failures are kept: with 2, the first of three is chosen again.
  config.remembered_failures = 2;
  LearnedPolicy forgetful(ManipulationModelHandle::create(ManipulationModelConfig::tiny(), 3), config);
  for (int k = 0; k < 3; ++k) forgetful.observe(chosen[static_cast<std::size_t>(k)], failure);
  const auto fourth = forgetful.choose(image, bin, 0, rng);
  ASSERT_TRUE(fourth.has_value());
  EXPECT_TRUE(repeats_failed_grasp(*fourth, {chosen.front()}, config));
}

// After a physics reset the simulation restored the scene: the grasp, even one that "held" something
// as the sim left it, is not tried again, and a reset shift does not make the policy forget.
TEST(LearnedPolicies, GraspsUndoneByAPhysicsResetAreNotRepeated) {
  const BinGeometry bin = test_bin();
  const OrthographicImage image = bin_image(bin, test_blocks(bin));
  const LearnedPolicyConfig config = always_grasping_config();
  LearnedPolicy policy(ManipulationModelHandle::create(ManipulationModelConfig::tiny(), 3), config);
  std::mt19937_64 rng(4);
  const auto first = policy.choose(image, bin, 0, rng);
  ASSERT_TRUE(first.has_value());
  Outcome reset;
  reset.physics_reset = true;
  reset.reward = 1.0;
  policy.observe(*first, reset);
  const auto second = policy.choose(image, bin, 0, rng);
  ASSERT_TRUE(second.has_value());
  EXPECT_FALSE(repeats_failed_grasp(*second, {*first}, config));
  Action shift = *second;
  shift.primitive = Primitive::shift_x;
  Outcome shift_reset;
  shift_reset.physics_reset = true;
  policy.observe(shift, shift_reset);
  const auto third = policy.choose(image, bin, 0, rng);
  ASSERT_TRUE(third.has_value());
  EXPECT_FALSE(repeats_failed_grasp(*third, {*first}, config));
}

TEST(LearnedPolicies, ShiftBelowThresholdAndEmptyBin) {
  HandMade h;
  const MapIndex grasp = h.central(1, Primitive::grasp_070);
  h.reward(grasp) = 0.5f;  // below 0.6: look for a shift
  const MapIndex shift = h.central(9, Primitive::shift_y, 2, 2);
  h.reward(shift) = 0.7f;
  LearnedPolicyConfig config;
  auto decision = h.choose(config);
  ASSERT_TRUE(decision.has_value());
  EXPECT_TRUE(same_index(decision->index, shift));
  EXPECT_NEAR(decision->best_grasp_reward, 0.5, 1e-6);

  // A weak shift: grasp the 0.5 anyway (above the 0.3 empty threshold).
  h.reward(shift) = 0.2f;
  decision = h.choose(config);
  ASSERT_TRUE(decision.has_value());
  EXPECT_TRUE(same_index(decision->index, grasp));

  // Without shifts likewise; below 0.3 everywhere: empty.
  config.shifts = false;
  h.reward(shift) = 0.7f;
  decision = h.choose(config);
  ASSERT_TRUE(decision.has_value());
  EXPECT_TRUE(same_index(decision->index, grasp));
  h.reward(grasp) = 0.25f;
  EXPECT_FALSE(h.choose(config).has_value());
  config.shifts = true;
  h.reward(shift) = 0.29f;
  EXPECT_FALSE(h.choose(config).has_value());
}

TEST(LearnedPolicies, MultipleMaximisesExpectedObjects) {
  HandMade h;
  const MapIndex sure_single = h.central(4, Primitive::grasp_050, 1, 1);
  h.reward(sure_single) = 0.95f;
  h.set_types(4, sure_single.v, sure_single.u, 0.05f, 0.95f, 0.0f);  // E = 0.95
  const MapIndex double_grasp = h.central(7, Primitive::grasp_086, -3, 2);
  h.reward(double_grasp) = 0.7f;
  h.set_types(7, double_grasp.v, double_grasp.u, 0.1f, 0.2f, 0.7f);  // E = 1.6
  const MapIndex unlikely = h.central(10, Primitive::grasp_070, 4, -4);
  h.reward(unlikely) = 0.5f;  // not predicted to succeed: ignored despite E = 2
  h.set_types(10, unlikely.v, unlikely.u, 0.0f, 0.0f, 1.0f);

  LearnedPolicyConfig config;
  auto decision = h.choose(config);
  ASSERT_TRUE(decision.has_value());
  EXPECT_TRUE(same_index(decision->index, sure_single));  // single: the highest reward

  config.objective = GraspObjective::multiple;
  decision = h.choose(config);
  ASSERT_TRUE(decision.has_value());
  EXPECT_TRUE(same_index(decision->index, double_grasp));
  EXPECT_NEAR(decision->score, 1.6, 1e-6);
  EXPECT_NEAR(decision->estimated_reward, 0.7, 1e-6);
  EXPECT_NEAR(expected_objects(h.maps, 7, double_grasp.v, double_grasp.u), 1.6, 1e-6);
}

TEST(LearnedPolicies, TopNAndEpsilonGreedy) {
  HandMade h;
  std::vector<MapIndex> top = {h.central(0, Primitive::grasp_025, 1, 0), h.central(6, Primitive::grasp_050, -2, 3),
                               h.central(12, Primitive::grasp_070, 0, -5)};
  float value = 0.9f;
  for (const auto& i : top) h.reward(i) = (value -= 0.01f);
  h.reward(h.central(3, Primitive::grasp_025, 5, 5)) = 0.8f;  // fourth
  LearnedPolicyConfig config;
  config.selection = ActionSelection::top_n;
  config.top_n = 3;
  std::map<int, int> seen;
  for (std::uint64_t seed = 0; seed < 60; ++seed) {
    const auto decision = h.choose(config, seed);
    ASSERT_TRUE(decision.has_value());
    const auto it = std::find_if(top.begin(), top.end(), [&](const MapIndex& i) { return same_index(i, decision->index); });
    ASSERT_NE(it, top.end()) << "chose a cell outside the top 3";
    ++seen[static_cast<int>(it - top.begin())];
  }
  EXPECT_EQ(seen.size(), 3u);

  // epsilon = 1: always a random valid action; epsilon = 0: greedy.
  config.selection = ActionSelection::epsilon_greedy;
  config.epsilon = 1.0;
  std::set<int> primitives;
  for (std::uint64_t seed = 0; seed < 40; ++seed) {
    const auto decision = h.choose(config, seed);
    ASSERT_TRUE(decision.has_value());
    EXPECT_TRUE(decision->explored);
    EXPECT_TRUE(h.bin.contains_xy(decision->action.pose.x, decision->action.pose.y));
    EXPECT_FALSE(fingers_hit_wall(decision->action, h.bin));
    primitives.insert(index_of(decision->action.primitive));
  }
  EXPECT_GE(primitives.size(), 4u);
  config.epsilon = 0.0;
  const auto greedy = h.choose(config);
  ASSERT_TRUE(greedy.has_value());
  EXPECT_TRUE(same_index(greedy->index, top[0]));
  EXPECT_FALSE(greedy->explored);
}

TEST(LearnedPolicies, EndToEndWithANetwork) {
  const BinGeometry bin = test_bin();
  const OrthographicImage image = bin_image(bin, test_blocks(bin));
  LearnedPolicyConfig config;
  config.maps.rotations = 4;
  config.empty_below_reward = 0.0;  // an untrained network: always act
  LearnedPolicy policy(ManipulationModelHandle::create(ManipulationModelConfig::tiny(), 3), config);
  EXPECT_EQ(policy.name(), "single");
  std::mt19937_64 rng(4);
  const auto start = std::chrono::steady_clock::now();
  const auto action = policy.choose(image, bin, 0, rng);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(action.has_value());
  ASSERT_TRUE(policy.last_decision().has_value());
  EXPECT_FALSE(fingers_hit_wall(*action, bin));
  EXPECT_TRUE(bin.contains_xy(action->pose.x, action->pose.y));
  std::printf("[ timing ] tiny network, 4 rotations: maps %.1f ms, whole decision %.1f ms\n",
              policy.last_maps().timing.total_ms, ms);

  LearnedPolicyConfig multiple;
  multiple.objective = GraspObjective::multiple;
  multiple.selection = ActionSelection::epsilon_greedy;
  EXPECT_EQ(LearnedPolicy(ManipulationModelHandle::create(ManipulationModelConfig::tiny(), 3), multiple).name(),
            "multiple_epsilon_greedy");

  const auto read = [](const char* text) {
    LearnedPolicyConfig c;
    const nlohmann::json json = nlohmann::json::parse(text);
    ConfigReader reader(json, "policy");
    c.read(reader);
    reader.reject_unknown_fields();
    return c;
  };
  const auto parsed = read(R"({"objective": "multiple", "selection": "top_n", "top_n": 7, "maps": {"rotations": 8}})");
  EXPECT_EQ(parsed.objective, GraspObjective::multiple);
  EXPECT_EQ(parsed.selection, ActionSelection::top_n);
  EXPECT_EQ(parsed.top_n, 7);
  EXPECT_EQ(parsed.maps.rotations, 8);
  EXPECT_THROW(read(R"({"objective": "greedy"})"), ConfigError);
  EXPECT_THROW(read(R"({"maps": {"rotation": 8}})"), ConfigError);
}

}  // namespace
}  // namespace pickahead
