#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>

#include "pickahead/robot/action_height.hpp"

namespace pickahead {
namespace {

constexpr double pi = std::numbers::pi;
constexpr double camera_height = 0.35;

// A depth image of a scene given as height(world x, world y) above the table, seen by a camera at
// (camera_x, camera_y, 0.35), yaw 0, 1000 px/m (1 mm pixels), 200 x 300 px.
OrthographicImage scene_image(const std::function<double(double, double)>& height, double camera_x = 0.0,
                              double camera_y = 0.0) {
  OrthographicImage image(200, 300, 1000.0, 0.22, 0.41, {camera_x, camera_y, camera_height, 0.0});
  for (int v = 0; v < image.height(); ++v) {
    for (int u = 0; u < image.width(); ++u) {
      double x = 0.0, y = 0.0;
      image.image_to_world(image.point_of_pixel(u, v), x, y);
      image.at(u, v) = static_cast<float>(camera_height - height(x, y));
    }
  }
  return image;
}

// An axis-aligned box of the given half sizes and height on the floor (pixel centres never lie on its
// edges when the edges are at whole millimetres plus 0.25 mm).
std::function<double(double, double)> block(double cx, double cy, double half_x, double half_y, double h) {
  return [=](double x, double y) { return std::abs(x - cx) < half_x && std::abs(y - cy) < half_y ? h : 0.0; };
}

const std::function<double(double, double)> floor_only = [](double, double) { return 0.0; };

TEST(ActionHeight, GraspOnFlatFloorIsTheJawClearance) {
  const OrthographicImage image = scene_image(floor_only);
  const ActionHeightRule rule;
  // centre: 0.35 + 0.015 = 0.365; jaws: 0.35 - 0 = 0.35; depth = min = 0.35 -> on the floor, clamped to
  // the minimum height. The original's 8 mm clearance: 0.342 -> 8 mm above the floor.
  ActionHeightRule original;
  original.grasp_above_jaw_m = 0.008;
  for (int p = 0; p < grasp_primitive_count; ++p) {
    const double z = action_height(image, 0.0, 0.0, 0.3, primitive_from_index(p));
    EXPECT_NEAR(z, std::max(rule.min_height_m, rule.grasp_above_jaw_m), 1e-6) << p;
    EXPECT_NEAR(z, 0.002, 1e-6);
    EXPECT_NEAR(action_height(image, 0.0, 0.0, 0.3, primitive_from_index(p), original), 0.008, 1e-6);
  }
}

TEST(ActionHeight, MinimumHeightClampsTheGrasp) {
  const OrthographicImage image = scene_image(floor_only);
  ActionHeightRule rule;
  rule.grasp_above_jaw_m = 0.0;  // the rule would put the finger tips on the floor
  EXPECT_NEAR(action_height(image, 0.0, 0.0, 0.0, Primitive::grasp_050, rule), rule.min_height_m, 1e-6);
  rule.min_height_m = 0.012;
  EXPECT_NEAR(action_height(image, 0.0, 0.0, 0.0, Primitive::grasp_050, rule), 0.012, 1e-6);
  rule.grasp_above_jaw_m = 0.02;  // above the minimum: the minimum does not apply
  EXPECT_NEAR(action_height(image, 0.0, 0.0, 0.0, Primitive::grasp_050, rule), 0.02, 1e-6);
}

TEST(ActionHeight, GraspOnABlockIsOneAndAHalfCentimetresBelowItsTop) {
  // A 2.5 cm cube at (0.0302, -0.0203): its top at depth 0.325, centre + 0.015 = 0.340 -> z = 0.010.
  const double cx = 0.0302, cy = -0.0203;
  const OrthographicImage image = scene_image(block(cx, cy, 0.0125, 0.0125, 0.025));
  for (const double a : {0.0, 0.4, pi / 2, -2.0}) {
    EXPECT_NEAR(action_height(image, cx, cy, a, Primitive::grasp_050), 0.01, 1e-6) << a;
    EXPECT_NEAR(action_height(image, cx, cy, a, Primitive::grasp_086), 0.01, 1e-6) << a;
  }
}

TEST(ActionHeight, GraspStaysAboveWhatIsUnderBothJaws) {
  // Cube at the origin between two 5 cm tall walls 3.1 cm away along world x: under both jaws of
  // grasp_050 at yaw 0 (jaw patch centres at +-(0.025 + 0.006)), but not at yaw pi/2 (the jaws are then
  // along world y).
  auto scene = [](double x, double y) {
    if (std::abs(x) < 0.01225 && std::abs(y) < 0.01225) return 0.025;
    if (std::abs(x) > 0.02825 && std::abs(x) < 0.03425 && std::abs(y) < 0.02) return 0.05;
    return 0.0;
  };
  const OrthographicImage image = scene_image(scene);
  // jaws: min depth 0.30 - 0 = 0.30 < centre 0.325 + 0.015 -> z = 0.35 - 0.30 = 0.05
  EXPECT_NEAR(action_height(image, 0.0, 0.0, 0.0, Primitive::grasp_050), 0.05, 1e-6);
  EXPECT_NEAR(action_height(image, 0.0, 0.0, pi, Primitive::grasp_050), 0.05, 1e-6);
  EXPECT_NEAR(action_height(image, 0.0, 0.0, pi / 2, Primitive::grasp_050), 0.01, 1e-6);
  // grasp_086's jaws (0.043 + 0.006 from the centre) are past the walls: the cube rule applies.
  EXPECT_NEAR(action_height(image, 0.0, 0.0, 0.0, Primitive::grasp_086), 0.01, 1e-6);
}

TEST(ActionHeight, GraspFollowsTheLowerJawPatch) {
  // The documented rule takes the max depth over the two jaws (the lower of the two jaw-patch tops):
  // a wall under only the +x jaw does not lift the grasp off the cube.
  auto scene = [](double x, double y) {
    if (std::abs(x) < 0.01225 && std::abs(y) < 0.01225) return 0.025;
    if (x > 0.02825 && x < 0.03425 && std::abs(y) < 0.02) return 0.05;
    return 0.0;
  };
  const OrthographicImage image = scene_image(scene);
  EXPECT_NEAR(action_height(image, 0.0, 0.0, 0.0, Primitive::grasp_050), 0.01, 1e-6);
  // A 2 cm step under both jaws and a thin 3 cm post under the centre: both jaws at 2 cm
  // (depth 0.33 - 0 = 0.33), centre 0.32 + 0.015 = 0.335 -> the jaws decide: z = 0.02.
  auto step = [](double x, double y) {
    if (std::abs(x) < 0.00525 && std::abs(y) < 0.02) return 0.03;
    return std::abs(x) > 0.02 ? 0.02 : 0.0;
  };
  EXPECT_NEAR(action_height(scene_image(step), 0.0, 0.0, 0.0, Primitive::grasp_050), 0.02, 1e-6);
}

TEST(ActionHeight, ShiftIsSevenMillimetresBelowTheDeepestPointButAboveTheFloor) {
  const ActionHeightRule rule;
  // Over the bare floor 7 mm below it is below the floor: min_height_m (the guarded descent stops on
  // the floor before anyway).
  EXPECT_NEAR(action_height(scene_image(floor_only), 0.0, 0.0, 0.0, Primitive::shift_x), rule.min_height_m, 1e-6);
  EXPECT_NEAR(action_height(scene_image(floor_only), 0.0, 0.0, 1.0, Primitive::shift_y), rule.min_height_m, 1e-6);
  // A 4 x 4 cm, 2.5 cm tall box covers the whole 1 x 3 cm centre patch: 7 mm into it, a floor the
  // descent stops above when the fingers press on the top.
  const OrthographicImage covered = scene_image(block(0.0, 0.0, 0.02025, 0.02025, 0.025));
  EXPECT_NEAR(action_height(covered, 0.0, 0.0, 0.0, Primitive::shift_x), 0.025 - rule.shift_below_deepest_m, 1e-6);
  EXPECT_NEAR(action_height(covered, 0.0, 0.0, pi / 2, Primitive::shift_y), 0.018, 1e-6);
  // Next to the 2.5 cm cube the patch reaches the floor on one side: the floor is the deepest point.
  const OrthographicImage cube = scene_image(block(0.0, 0.0, 0.01225, 0.01225, 0.025));
  EXPECT_NEAR(action_height(cube, -0.009, 0.0, 0.0, Primitive::shift_x), rule.min_height_m, 1e-6);
  EXPECT_NEAR(action_height(cube, 0.0, 0.0, 0.0, Primitive::shift_x), rule.min_height_m, 1e-6);  // y extent 3 cm
}

TEST(ActionHeight, ShiftPatchFollowsTheYaw) {
  // A bar 1.6 cm wide in x and 6 cm long in y: the 1 x 3 cm centre patch fits on it at yaw 0, but at
  // yaw pi/2 the patch lies along world x (3 cm) and reaches the floor.
  const OrthographicImage bar = scene_image(block(0.0, 0.0, 0.00825, 0.03025, 0.02));
  EXPECT_NEAR(action_height(bar, 0.0, 0.0, 0.0, Primitive::shift_x), 0.013, 1e-6);
  EXPECT_NEAR(action_height(bar, 0.0, 0.0, pi / 2, Primitive::shift_x), 0.002, 1e-6);
}

TEST(ActionHeight, WorksInAnImageOfAnOffsetCamera) {
  // The camera above bin 0 at negative x: world coordinates, not image coordinates, pick the patch.
  const double cx = -0.111, cy = 0.05;
  const OrthographicImage image = scene_image(block(cx + 0.0202, cy + 0.0302, 0.0125, 0.0125, 0.025), cx, 0.0);
  EXPECT_NEAR(action_height(image, cx + 0.0202, cy + 0.0302, 0.2, Primitive::grasp_050), 0.01, 1e-6);
  EXPECT_NEAR(action_height(image, cx - 0.05, cy, 0.2, Primitive::grasp_050), 0.002, 1e-6);
}

TEST(ActionHeight, MissingPixelsAreIgnored) {
  OrthographicImage image = scene_image(block(0.0, 0.0, 0.0125, 0.0125, 0.025));
  // Holes in every other pixel of the cube top and of the floor: the statistics use the rest.
  for (int v = 0; v < image.height(); v += 2) {
    for (int u = 0; u < image.width(); u += 2) image.at(u, v) = 0.0f;
  }
  EXPECT_NEAR(action_height(image, 0.0, 0.0, 0.0, Primitive::grasp_050), 0.01, 1e-6);
  // A shift over the floor: 7 mm below it is below the floor, so the lowest height.
  EXPECT_NEAR(action_height(image, -0.06, 0.0, 0.0, Primitive::shift_x), ActionHeightRule{}.min_height_m, 1e-6);
  // Nothing measured at all: treated as the table plane.
  OrthographicImage blank(200, 300, 1000.0, 0.22, 0.41, {0.0, 0.0, camera_height, 0.0});
  EXPECT_NEAR(action_height(blank, 0.0, 0.0, 0.0, Primitive::grasp_050), 0.002, 1e-6);
  EXPECT_NEAR(action_height(blank, 0.0, 0.0, 0.0, Primitive::shift_y), ActionHeightRule{}.min_height_m, 1e-6);
}

TEST(PatchDepth, StatisticsOverARotatedRectangle) {
  // Height rises linearly with world x: 0.1 m per m, so over a 1 cm patch along x the depth spans 1 mm.
  const OrthographicImage ramp = scene_image([](double x, double) { return 0.02 + 0.1 * x; });
  const double median = patch_depth(ramp, 0.0, 0.0, 0.0, 0.0, 0.01, 0.03, PatchStatistic::median);
  const double lo = patch_depth(ramp, 0.0, 0.0, 0.0, 0.0, 0.01, 0.03, PatchStatistic::min);
  const double hi = patch_depth(ramp, 0.0, 0.0, 0.0, 0.0, 0.01, 0.03, PatchStatistic::max);
  EXPECT_NEAR(median, 0.33, 1e-4);
  EXPECT_NEAR(hi - lo, 0.001, 2e-4);  // pixel centres at +-4.5 mm
  EXPECT_LT(lo, median);
  EXPECT_LT(median, hi);
  // At yaw pi/2 the patch's 1 cm side lies along world y, its 3 cm side along x: 3 mm of depth.
  const double lo90 = patch_depth(ramp, 0.0, 0.0, pi / 2, 0.0, 0.01, 0.03, PatchStatistic::min);
  const double hi90 = patch_depth(ramp, 0.0, 0.0, pi / 2, 0.0, 0.01, 0.03, PatchStatistic::max);
  EXPECT_NEAR(hi90 - lo90, 0.003, 2e-4);
  // An offset along the gripper x axis: at yaw pi/2 that is world +y, where the ramp is flat.
  EXPECT_NEAR(patch_depth(ramp, 0.0, 0.0, pi / 2, 0.04, 0.01, 0.01, PatchStatistic::median), 0.33, 1e-4);
  EXPECT_NEAR(patch_depth(ramp, 0.0, 0.0, 0.0, 0.04, 0.01, 0.01, PatchStatistic::median), 0.326, 1e-4);
}

}  // namespace
}  // namespace pickahead
