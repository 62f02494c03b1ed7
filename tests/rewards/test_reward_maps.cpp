// Reward maps against the network on explicitly cropped windows, and the learned policy end to end with
// a network. The policies' choices on hand-made maps are in test_learned_policies.cpp and
// test_lower_confidence_bound.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "hand_made_maps.hpp"
#include "pickahead/agent/learned_policy.hpp"
#include "pickahead/rewards/reward_maps.hpp"
#include "pickahead/rewards/reward_uncertainty.hpp"
#include "pickahead/models/manipulation_model.hpp"
#include "pickahead/models/model_input.hpp"
#include "pickahead/robot/gripper.hpp"

namespace pickahead {
namespace {

using test::bin_image;
using test::test_bin;
using test::test_blocks;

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

// A region (region_side_m) is the centre of the whole-image map: the same cells, poses and values, only
// fewer of them. (The cost of both is BM_RewardMaps in bench/.)
TEST(RewardMaps, RegionIsTheCentreOfTheWholeMap) {
  const BinGeometry bin = test_bin();
  const OrthographicImage image = bin_image(bin, test_blocks(bin), 0.4);
  const auto model = test_model(ManipulationModelConfig{}, 23);
  RewardMapConfig whole_config;
  whole_config.rotations = 4;
  const RewardMaps whole = compute_reward_maps(model, image, whole_config);
  const auto& gw = whole.geometry;
  // A region side of an even number of spacings fewer keeps the cells on the whole map's grid.
  constexpr int border_cells = 9;
  const int region_cells = gw.cols - 2 * border_cells;
  RewardMapConfig region_config = whole_config;
  region_config.region_side_m = (region_cells - 1) * gw.spacing_m;
  const RewardMaps region = compute_reward_maps(model, image, region_config);
  const auto& gr = region.geometry;
  ASSERT_EQ(gr.rows, region_cells);
  ASSERT_EQ(gr.cols, region_cells);
  ASSERT_EQ(gr.angles, gw.angles);
  ASSERT_LT(gr.canvas_px, gw.canvas_px);
  float low = 1.0f, high = 0.0f;
  for (int r = 0; r < gr.rotations(); ++r) {
    for (int v = 0; v < gr.rows; ++v) {
      for (int u = 0; u < gr.cols; ++u) {
        const Pose a = gr.pose(image, r, v, u);
        const Pose b = gw.pose(image, r, v + border_cells, u + border_cells);
        ASSERT_NEAR(a.x, b.x, 1e-12);
        ASSERT_NEAR(a.y, b.y, 1e-12);
        ASSERT_DOUBLE_EQ(a.a, b.a);
        for (int p = 0; p < primitive_count; ++p) {
          const float value = region.reward({r, primitive_from_index(p), v, u});
          EXPECT_NEAR(value, whole.reward({r, primitive_from_index(p), v + border_cells, u + border_cells}), 1e-4)
              << "r " << r << " p " << p << " v " << v << " u " << u;
          low = std::min(low, value);
          high = std::max(high, value);
        }
        for (int t = 0; t < manipulation_type_count; ++t) {
          EXPECT_NEAR(region.type_probability(r, static_cast<GraspType>(t), v, u),
                      whole.type_probability(r, static_cast<GraspType>(t), v + border_cells, u + border_cells), 1e-4);
        }
      }
    }
  }
  EXPECT_GT(high - low, 0.05) << "the test network's outputs barely vary; the comparison would be weak";
}

// Every cell of `blocks` agrees with `reference` (to float tolerance), every other cell is 0.
void expect_maps_match(const RewardMaps& maps, const RewardMaps& reference, const CellBlocks& blocks,
                       const std::string& what) {
  const auto& g = maps.geometry;
  ASSERT_EQ(maps.rewards.size(), reference.rewards.size()) << what;
  ASSERT_EQ(maps.types.size(), reference.types.size()) << what;
  int mismatches = 0;
  for (int r = 0; r < g.rotations(); ++r) {
    for (int v = 0; v < g.rows; ++v) {
      for (int u = 0; u < g.cols; ++u) {
        const bool computed = blocks[static_cast<std::size_t>(r)].contains(v, u);
        for (int p = 0; p < primitive_count; ++p) {
          const MapIndex i{r, primitive_from_index(p), v, u};
          const float expected = computed ? reference.reward(i) : 0.0f;
          if (std::abs(maps.reward(i) - expected) > 1e-5f && ++mismatches <= 5) {
            ADD_FAILURE() << what << ": reward r " << r << " p " << p << " v " << v << " u " << u << ": "
                          << maps.reward(i) << " vs " << expected;
          }
        }
        for (int t = 0; t < manipulation_type_count; ++t) {
          const auto type = static_cast<GraspType>(t);
          const float expected = computed ? reference.type_probability(r, type, v, u) : 0.0f;
          if (std::abs(maps.type_probability(r, type, v, u) - expected) > 1e-5f && ++mismatches <= 5) {
            ADD_FAILURE() << what << ": type r " << r << " t " << t << " v " << v << " u " << u;
          }
        }
      }
    }
  }
  EXPECT_EQ(mismatches, 0) << what;
}

// cells_in_bin is the exact bounding block of the cells the policy counts as inside (plus the margin).
TEST(RewardMaps, CellsInBinBoundTheCellsWhoseCentreIsInTheBin) {
  const BinGeometry bin = test_bin();
  for (const double camera_yaw : {0.0, 0.4}) {
    const OrthographicImage image = bin_image(bin, {}, camera_yaw);
    RewardMapConfig config;  // 16 rotations
    const auto g = reward_map_geometry(image, ManipulationModelConfig{}, config);
    for (const int margin : {0, 2}) {
      const CellBlocks blocks = cells_in_bin(g, image, bin, margin);
      ASSERT_EQ(blocks.size(), 16u);
      std::size_t inside_cells = 0;
      for (int r = 0; r < g.rotations(); ++r) {
        CellBlock bound{g.rows, 0, g.cols, 0};
        for (int v = 0; v < g.rows; ++v) {
          for (int u = 0; u < g.cols; ++u) {
            const Pose p = g.pose(image, r, v, u);
            if (!bin.contains_xy(p.x, p.y)) continue;
            ++inside_cells;
            bound = {std::min(bound.v_begin, v), std::max(bound.v_end, v + 1), std::min(bound.u_begin, u),
                     std::max(bound.u_end, u + 1)};
          }
        }
        const CellBlock grown{std::max(0, bound.v_begin - margin), std::min(g.rows, bound.v_end + margin),
                              std::max(0, bound.u_begin - margin), std::min(g.cols, bound.u_end + margin)};
        EXPECT_EQ(blocks[static_cast<std::size_t>(r)], grown) << "yaw " << camera_yaw << " rotation " << r;
      }
      if (margin == 0) {
        std::printf("[ in bin ] yaw %.1f: %zu of %d cells have their centre in the bin, %zu in the blocks\n",
                    camera_yaw, inside_cells, g.rotations() * g.rows * g.cols, cell_count(blocks));
      }
    }
  }
  // A bin elsewhere has no cell.
  BinGeometry far = bin;
  far.center_x_m += 2.0;
  const OrthographicImage image = bin_image(bin, {});
  const auto g = reward_map_geometry(image, ManipulationModelConfig{}, RewardMapConfig{});
  EXPECT_EQ(cell_count(cells_in_bin(g, image, far)), 0u);
}

// Maps of some cells only equal the full maps there (the sub-canvases are the canvas's own pixels) and
// are 0 elsewhere; recompute_cells rewrites the cells asked for.
TEST(RewardMaps, MapsOfBlocksEqualTheFullMapsThere) {
  const BinGeometry bin = test_bin();
  const OrthographicImage image = bin_image(bin, test_blocks(bin), 0.4);
  const auto model = test_model(ManipulationModelConfig{}, 24);
  RewardMapConfig config;
  config.rotations = 5;
  config.outside_depth_m = 0.35;
  const RewardMaps full = compute_reward_maps(model, image, config);
  const auto& g = full.geometry;
  EXPECT_EQ(full.computed, all_cell_blocks(g));
  const CellBlocks in_bin = cells_in_bin(g, image, bin);
  const RewardMaps part = compute_reward_maps(model, image, config, in_bin);
  EXPECT_EQ(part.computed, in_bin);
  expect_maps_match(part, full, in_bin, "cells in the bin");
  EXPECT_LT(cell_count(in_bin), cell_count(all_cell_blocks(g)));

  // Blocks of very different sizes (batched and alone), one empty, one on the map's last row and column.
  CellBlocks odd(g.angles.size());
  odd[0] = {0, 3, 0, g.cols};
  odd[1] = {g.rows - 4, g.rows, g.cols - 1, g.cols};
  odd[3] = {10, 30, 5, 12};
  odd[4] = {2, 3, 7, 8};
  const RewardMaps odd_maps = compute_reward_maps(model, image, config, odd);
  expect_maps_match(odd_maps, full, odd, "odd blocks");

  // Recomputing cells of other maps on this image rewrites exactly those cells.
  const OrthographicImage empty_bin = bin_image(bin, {}, 0.4);
  RewardMaps updated = compute_reward_maps(model, empty_bin, config, in_bin);
  const RewardMaps empty_maps = updated;
  const CellBlocks rewritten = intersect(odd, in_bin);
  recompute_cells(updated, model, image, config, rewritten);
  for (int r = 0; r < g.rotations(); ++r) {
    for (int v = 0; v < g.rows; ++v) {
      for (int u = 0; u < g.cols; ++u) {
        const MapIndex i{r, Primitive::grasp_050, v, u};
        const float expected = rewritten[static_cast<std::size_t>(r)].contains(v, u) ? full.reward(i)
                                                                                     : empty_maps.reward(i);
        ASSERT_NEAR(updated.reward(i), expected, 1e-5f) << "r " << r << " v " << v << " u " << u;
      }
    }
  }
  EXPECT_THROW(recompute_cells(updated, model, image, config, odd), std::invalid_argument);
  CellBlocks outside(g.angles.size());
  outside[0] = {0, g.rows + 1, 0, 1};
  EXPECT_THROW(compute_reward_maps(model, image, config, outside), std::invalid_argument);
}

// A random rectangle of new depth somewhere in the image (also across the bin's edge and the image's).
OrthographicImage with_random_patch(const OrthographicImage& image, std::mt19937_64& rng, bool at_edge) {
  OrthographicImage changed = image;
  std::uniform_int_distribution<int> size(1, 40);
  const int w = size(rng), h = size(rng);
  std::uniform_int_distribution<int> u0(-w / 2, image.width() - w / 2), v0(-h / 2, image.height() - h / 2);
  int u = u0(rng), v = v0(rng);
  if (at_edge) {  // straddling the wall tops of the image's margin
    u = std::uniform_int_distribution<int>(0, 1)(rng) == 0 ? -w / 2 + 12 : image.width() - 12 - w / 2;
  }
  std::uniform_real_distribution<float> depth(0.29f, 0.35f);
  const float d = depth(rng);
  for (int y = std::max(0, v); y < std::min(image.height(), v + h); ++y) {
    for (int x = std::max(0, u); x < std::min(image.width(), u + w); ++x) changed.at(x, y) = d;
  }
  return changed;
}

// The cells whose window does not see a changed pixel crop exactly the same window before and after:
// cells_seeing misses none of the others.
TEST(RewardMaps, CellsSeeingHoldEveryCellWhoseWindowChanged) {
  const BinGeometry bin = test_bin();
  std::mt19937_64 rng(31);
  for (const double camera_yaw : {0.0, 0.4}) {
    const OrthographicImage image = bin_image(bin, test_blocks(bin), camera_yaw);
    RewardMapConfig config;
    config.rotations = 3;
    const auto g = reward_map_geometry(image, ManipulationModelConfig{}, config);
    for (int trial = 0; trial < 6; ++trial) {
      const OrthographicImage changed = with_random_patch(image, rng, trial % 2 == 1);
      const std::vector<PixelBox> rows = changed_pixels(image, changed);
      ASSERT_FALSE(rows.empty());
      const CellBlocks seeing = cells_seeing(g, changed, rows);
      std::size_t differing = 0;
      for (int r = 0; r < g.rotations(); ++r) {
        const auto canvas = [&](const OrthographicImage& from) {
          return crop_window_part(from, g.canvas_pose(r), g.canvas_side_m(), g.canvas_px, 0, g.canvas_px, 0,
                                  g.canvas_px);
        };
        const std::vector<float> before = canvas(image), after = canvas(changed);
        for (int v = 0; v < g.rows; ++v) {
          for (int u = 0; u < g.cols; ++u) {
            bool same = true;
            for (int j = 2 * v; j < 2 * v + 31 && same; ++j) {
              for (int i = 2 * u; i < 2 * u + 31; ++i) {
                const std::size_t k = static_cast<std::size_t>(j) * g.canvas_px + i;
                if (before[k] != after[k]) {
                  same = false;
                  break;
                }
              }
            }
            if (same) continue;
            ++differing;
            ASSERT_TRUE(seeing[static_cast<std::size_t>(r)].contains(v, u))
                << "yaw " << camera_yaw << " trial " << trial << " r " << r << " v " << v << " u " << u;
          }
        }
      }
      EXPECT_GT(differing, 0u);
      // Not much more than needed: the blocks hold at most a few times the cells that changed.
      EXPECT_LT(cell_count(seeing), 4 * differing + 200) << "trial " << trial;
    }
  }
  const OrthographicImage image = bin_image(bin, {});
  EXPECT_TRUE(changed_pixels(image, image).empty());
  // A rotated square changes rows of pixels whose bounding box in a canvas turned with it is much tighter
  // than the image-axis box of all of them.
  OrthographicImage turned = image;
  patch_window(turned, turned.data(), WindowPose{{0.0, 0.0}, 0.6}, 0.1, 32, std::vector<float>(32 * 32, 0.3f),
               PatchMode::replace);
  const std::vector<PixelBox> rows = changed_pixels(image, turned);
  PixelBox all{image.width(), 0, image.height(), 0};
  for (const PixelBox& row : rows) {
    EXPECT_EQ(row.v_end, row.v_begin + 1);
    all = {std::min(all.u_begin, row.u_begin), std::max(all.u_end, row.u_end), std::min(all.v_begin, row.v_begin),
           std::max(all.v_end, row.v_end)};
  }
  RewardMapConfig aligned;  // rotation 1 turned with the square
  aligned.rotations = 2;
  aligned.max_angle_rad = 0.6;
  const auto g = reward_map_geometry(image, ManipulationModelConfig{}, aligned);
  EXPECT_LT(cell_count(cells_seeing(g, turned, rows)), cell_count(cells_seeing(g, turned, {all})));
  EXPECT_THROW(changed_pixels(image, OrthographicImage(10, 10, 1000.0, 0.22, 0.41)), std::invalid_argument);
}

// The cache's maps after random patches equal a full recomputation of the region, at several rotations,
// with patches inside the bin and at its edge; it recomputes less than the region for small patches,
// nothing for an unchanged image, and everything when the model's weights or the region change.
TEST(RewardMaps, CacheAfterPatchesEqualsAFullRecomputation) {
  const BinGeometry bin = test_bin();
  std::mt19937_64 rng(41);
  for (const int rotations : {1, 4, 7}) {
    const double camera_yaw = rotations == 4 ? 0.4 : 0.0;
    OrthographicImage image = bin_image(bin, test_blocks(bin), camera_yaw);
    const auto model = test_model(ManipulationModelConfig::tiny(), 25);
    RewardMapConfig config;
    config.rotations = rotations;
    const auto g = reward_map_geometry(image, model.config(), config);
    const CellBlocks region = cells_in_bin(g, image, bin, 1);
    RewardMapCache cache;
    cache.compute(model, image, config, region);
    EXPECT_TRUE(cache.last_update().full);
    for (int step = 0; step < 6; ++step) {
      image = with_random_patch(image, rng, step % 3 == 2);
      const RewardMaps& maps = cache.compute(model, image, config, region);
      EXPECT_FALSE(cache.last_update().full);
      EXPECT_LT(cache.last_update().recomputed, cache.last_update().region_cells);
      expect_maps_match(maps, compute_reward_maps(model, image, config), region,
                        "rotations " + std::to_string(rotations) + " step " + std::to_string(step));
    }
    cache.compute(model, image, config, region);
    EXPECT_EQ(cache.last_update().recomputed, 0u);
    // New weights: everything again.
    {
      torch::NoGradGuard no_grad;
      torch_module(model)->parameters().front().add_(0.01);
    }
    const RewardMaps& retrained = cache.compute(model, image, config, region);
    EXPECT_TRUE(cache.last_update().full);
    expect_maps_match(retrained, compute_reward_maps(model, image, config), region, "new weights");
    cache.compute(model, image, config, cells_in_bin(g, image, bin));
    EXPECT_TRUE(cache.last_update().full);
  }
}


// A cheap learned-policy config that always grasps (never shifts, never calls the bin empty).
LearnedPolicyConfig always_grasping_config() {
  LearnedPolicyConfig config;
  config.maps.rotations = 4;
  config.empty_below_reward = 0.0;
  config.shift_below_grasp_reward = 0.0;
  return config;
}

// LearnedPolicy remembers failures per bin, forgets them at a success or a shift there, and keeps the
// most recent remembered_failures.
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

TEST(LearnedPolicies, EndToEndWithANetwork) {
  const BinGeometry bin = test_bin();
  const OrthographicImage image = bin_image(bin, test_blocks(bin));
  LearnedPolicyConfig config;
  config.maps.rotations = 4;
  config.empty_below_reward = 0.0;  // an untrained network: always act
  LearnedPolicy policy(ManipulationModelHandle::create(ManipulationModelConfig::tiny(), 3), config);
  EXPECT_EQ(policy.name(), "single");
  std::mt19937_64 rng(4);
  const auto action = policy.choose(image, bin, 0, rng);
  ASSERT_TRUE(action.has_value());
  ASSERT_TRUE(policy.last_decision().has_value());
  EXPECT_FALSE(fingers_hit_wall(*action, bin));
  EXPECT_TRUE(bin.contains_xy(action->pose.x, action->pose.y));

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

// The policy's maps (cells in the bin, updated where the state changed) give the decisions that the full
// maps of each state give, on measured and on predicted states (with sigma_a), for `single` and for
// `multiple` with a neighbourhood score (which reads cells next to the bin's).
TEST(LearnedPolicies, DecisionsOnTheCachedMapsEqualThoseOnFullMaps) {
  const BinGeometry bin = test_bin();
  const auto model = test_model(ManipulationModelConfig::tiny(), 26);
  for (const bool multiple : {false, true}) {
    LearnedPolicyConfig config;
    config.maps.rotations = 4;
    config.empty_below_reward = 0.0;
    if (multiple) {
      config.objective = GraspObjective::multiple;
      config.multiple_min_grasp_reward = 0.0;
      config.grasp_neighbourhood_cells = 2;
    }
    LearnedPolicy policy(model, config);
    std::mt19937_64 rng(51);
    Observation state = Observation::measured(bin_image(bin, test_blocks(bin)), 0, bin);
    for (int step = 0; step < 6; ++step) {
      if (step > 0) {  // a predicted state: a patch with a variance of (3 mm)^2
        const OrthographicImage before = state.image;
        state.image = with_random_patch(before, rng, step % 3 == 2);
        if (state.variance_m2.empty()) state.variance_m2.assign(state.image.data().size(), 0.0f);
        for (const PixelBox& row : changed_pixels(before, state.image)) {
          for (int u = row.u_begin; u < row.u_end; ++u) {
            state.variance_m2[static_cast<std::size_t>(row.v_begin) * state.image.width() + u] += 9e-6f;
          }
        }
        state.source = ImageSource::predicted;
        ++state.steps_since_image;
      }
      std::mt19937_64 rng_a(static_cast<std::uint64_t>(step)), rng_b(static_cast<std::uint64_t>(step));
      const auto decided = policy.decide(state, rng_a);
      if (step > 0) {
        EXPECT_FALSE(policy.last_map_update().full);
      }
      const RewardMaps full = compute_reward_maps(model, state.image, config.maps);
      std::optional<ActionUncertainty> uncertainty;
      if (state.has_variance()) {
        uncertainty = ActionUncertainty{config.lcb_alpha, config.lcb_initial_candidates,
                                        [&](const std::vector<MapIndex>& cells) {
                                          return reward_variance_exact(model, full.geometry, state.image,
                                                                       state.variance_m2, config.maps, cells);
                                        }};
      }
      const auto expected = choose_from_maps(full, state.image, bin, 0, config, rng_b, {},
                                             uncertainty ? &*uncertainty : nullptr);
      ASSERT_EQ(decided.has_value(), expected.has_value()) << "step " << step;
      if (!expected) continue;
      const MapIndex& a = policy.last_decision()->index;
      const MapIndex& b = expected->index;
      EXPECT_TRUE(a.rotation == b.rotation && a.primitive == b.primitive && a.v == b.v && a.u == b.u)
          << "multiple " << multiple << " step " << step << ": r " << a.rotation << " v " << a.v << " u " << a.u
          << " instead of r " << b.rotation << " v " << b.v << " u " << b.u;
      EXPECT_NEAR(*decided->estimated_reward, expected->estimated_reward, 1e-5);
      EXPECT_NEAR(*decided->estimated_sigma, expected->sigma.value_or(0.0), 1e-5);
    }
  }
}

}  // namespace
}  // namespace pickahead
