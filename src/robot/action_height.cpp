#include "pickahead/robot/action_height.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace pickahead {

const ConfigSchema<ActionHeightRule>& ActionHeightRule::schema() {
  using C = ActionHeightRule;
  constexpr double max_offset_m = 0.05;
  static const auto schema =
      ConfigSchema<C>()
          .field("grasp_below_center_m", &C::grasp_below_center_m, -max_offset_m, max_offset_m,
                 "grasp: finger tips this far below the centre patch's median surface (m)")
          .field("grasp_above_jaw_m", &C::grasp_above_jaw_m, -max_offset_m, max_offset_m,
                 "grasp: but no lower than this above the top of the lower jaw patch (m; the original's 0.008)")
          .field("shift_below_deepest_m", &C::shift_below_deepest_m, -max_offset_m, max_offset_m,
                 "shift: finger tips this far below the deepest point of the centre patch (m)")
          .field("min_height_m", &C::min_height_m, 0.0, max_offset_m, "never below this height above the floor (m)");
  return schema;
}

double patch_depth(const OrthographicImage& image, double world_x, double world_y, double a, double offset_x_m,
                   double size_x_m, double size_y_m, PatchStatistic statistic) {
  // The patch centre in the world, then in the image plane; the patch axes in the image plane follow the
  // gripper yaw relative to the camera yaw (image y points along world -y).
  const double cx = world_x + offset_x_m * std::cos(a);
  const double cy = world_y + offset_x_m * std::sin(a);
  const ImagePoint center = image.world_to_image(cx, cy);
  const double rel = a - image.camera().a;
  // Gripper x and y axes in image coordinates (image y points along world -y); the sign of v does not
  // matter below, only |projection| is compared.
  const double ux = std::cos(rel), uy = -std::sin(rel);
  const double vx = std::sin(rel), vy = std::cos(rel);
  const double half_x = size_x_m / 2, half_y = size_y_m / 2;
  const double reach = std::hypot(half_x, half_y);

  double u0, v0, u1, v1;
  image.pixel_of_point({center.x - reach, center.y - reach}, u0, v0);
  image.pixel_of_point({center.x + reach, center.y + reach}, u1, v1);
  std::vector<float> values;
  for (int v = std::max(0, static_cast<int>(std::floor(v0))); v <= std::min(image.height() - 1, static_cast<int>(v1));
       ++v) {
    for (int u = std::max(0, static_cast<int>(std::floor(u0))); u <= std::min(image.width() - 1, static_cast<int>(u1));
         ++u) {
      const float d = image.at(u, v);
      if (d <= 0.0f) continue;
      const ImagePoint p = image.point_of_pixel(u, v);
      const double dx = p.x - center.x, dy = p.y - center.y;
      // Project on both gripper axes and compare with the half sizes.
      if (std::abs(dx * ux + dy * uy) <= half_x && std::abs(dx * vx + dy * vy) <= half_y) values.push_back(d);
    }
  }
  if (values.empty()) return image.camera().z;  // nothing measured: treat as the table plane
  switch (statistic) {
    case PatchStatistic::min:
      return *std::min_element(values.begin(), values.end());
    case PatchStatistic::max:
      return *std::max_element(values.begin(), values.end());
    case PatchStatistic::median:
    default: {
      const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
      std::nth_element(values.begin(), mid, values.end());
      return *mid;
    }
  }
}

double action_height(const OrthographicImage& image, double world_x, double world_y, double a, Primitive primitive,
                     const ActionHeightRule& rule) {
  double depth = 0.0;
  if (is_grasp(primitive)) {
    const double center = patch_depth(image, world_x, world_y, a, 0.0, rule.center_patch_x_m, rule.center_patch_y_m,
                                      PatchStatistic::median);
    const double jaw_offset = pre_shaped_opening_m(primitive) / 2 + rule.jaw_patch_x_m / 2;
    double jaws = -1e9;
    for (const double side : {-1.0, 1.0}) {
      const double top = patch_depth(image, world_x, world_y, a, side * jaw_offset, rule.jaw_patch_x_m,
                                     rule.jaw_patch_y_m, PatchStatistic::min);
      jaws = std::max(jaws, top - rule.grasp_above_jaw_m);
    }
    depth = std::min(center + rule.grasp_below_center_m, jaws);
  } else {
    depth = patch_depth(image, world_x, world_y, a, 0.0, rule.center_patch_x_m, rule.center_patch_y_m,
                        PatchStatistic::max) +
            rule.shift_below_deepest_m;
  }
  return std::max(rule.min_height_m, image.height_of_depth(depth));
}

}  // namespace pickahead
