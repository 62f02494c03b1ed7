#pragma once
// Height of an action from the depth image, the rule of the original implementation (docs/architecture.md,
// "Action height").

#include "pickahead/core/config_schema.hpp"
#include "pickahead/core/types.hpp"
#include "pickahead/image/orthographic_image.hpp"

namespace pickahead {

// Geometry of the patches the rule looks at, in meters, in the gripper frame (x = closing direction).
struct ActionHeightRule {
  double center_patch_x_m = 0.01;   // between the fingers, along the closing direction
  double center_patch_y_m = 0.03;
  double jaw_patch_x_m = 0.012;     // under each finger at the pre-shaped opening
  double jaw_patch_y_m = 0.03;
  double grasp_below_center_m = 0.015;  // grasp: finger tips this far below the centre surface (median)
  // ... but no lower than this above the top of the lower of the two jaw patches (in camera depth the
  // max over the jaws of their min depth; the finger over a higher neighbour may still touch it, as in
  // the original rule)
  // (0 since issue 13: the original's 8 mm left low boxes and discs grasped with the finger tips 10-14 mm
  // above the floor; single on mixed, old M, seeds 100-139: 93.5 % at 8 mm, 95.4 % at 4, 95.8 % at 2,
  // 96.2 % at 0, 96.5 % at -4 mm; fresh seeds 1000-1039: 94.0 % at 8 mm, 95.1 % at 0)
  double grasp_above_jaw_m = 0.0;
  // shift: finger tips this far below the deepest point of the centre patch, as the original: a floor
  // for the guarded descent, which stops on the surface first and so presses on what is there
  double shift_below_deepest_m = 0.007;
  double min_height_m = 0.002;          // never below the floor

  // The four offsets above (the patch sizes are the gripper's, not settings).
  static const ConfigSchema<ActionHeightRule>& schema();
};

// Statistic of the depth (meters from the camera) over a rectangle of the gripper frame centred at
// `offset_x_m` along the gripper x axis of pose (x, y, a); missing pixels are ignored.
enum class PatchStatistic { median, min, max };
double patch_depth(const OrthographicImage& image, double world_x, double world_y, double a, double offset_x_m,
                   double size_x_m, double size_y_m, PatchStatistic statistic);

// Finger tip height (m above the table) for an action at world (x, y), yaw a.
//  grasp: depth = min(median(centre) + 0.015, max over jaws of (min(jaw) - grasp_above_jaw_m))
//  shift: depth = max(centre) + 0.007 (7 mm below the deepest point under the closed fingers)
double action_height(const OrthographicImage& image, double world_x, double world_y, double a, Primitive primitive,
                     const ActionHeightRule& rule = {});

}  // namespace pickahead
