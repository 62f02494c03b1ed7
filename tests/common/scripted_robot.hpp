#pragma once
// A fake two-bin robot for the tests of the loops that drive a Robot (the acting loop, Box and Blocks):
// its images show a block while a bin holds objects (so that bin_looks_empty works on them), what each
// action does is scripted by hooks, and it keeps its own ledger of what happened, to compare with a
// loop's bookkeeping.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <functional>
#include <optional>
#include <vector>

#include "pickahead/core/types.hpp"
#include "pickahead/image/orthographic_image.hpp"
#include "pickahead/robot/robot.hpp"

namespace pickahead::test {

// The camera of every bin, looking down at its centre: the floor at camera_height_m, and while the bin
// holds anything one block (whatever the count) in the middle of the image.
struct ScriptedCamera {
  int width_px = 60;
  int height_px = 90;
  double pixels_per_m = 333.0;
  double camera_height_m = 0.35;
  int block_half_side_px = 14;  // the block covers the pixels this close to the image centre along u and v
  double block_height_m = 0.025;
};

// What the robot counted, independently of any loop.
struct ScriptedLedger {
  std::vector<int> image_bins;  // the bin of each image taken, in order
  int grasps = 0;               // executed (refusals are not)
  int shifts = 0;
  int refused = 0;
  int measured_successes = 0;  // grasps reported with reward 1
  int arrived = 0;             // objects that reached the other bin
  int images() const { return static_cast<int>(image_bins.size()); }
  int bin_changes() const {
    int changes = 0;
    for (std::size_t k = 1; k < image_bins.size(); ++k) changes += image_bins[k] != image_bins[k - 1] ? 1 : 0;
    return changes;
  }
};

// Every grasp in a bin that holds something succeeds and takes `carried` objects to the other bin,
// unless `refuse` refuses the action (a collision: no time, nothing moves) or `fail` makes it fail.
// Shifts cost time and move nothing. Robot time is the sum of `time_costs` over images and executed actions.
class ScriptedRobot final : public Robot {
 public:
  std::vector<int> objects = {3, 0};  // per bin
  RobotTimeModel time_costs;
  ScriptedCamera camera;
  std::function<bool(const Action&)> refuse = [](const Action&) { return false; };
  std::function<bool(const Action&)> fail = [](const Action&) { return false; };
  // How many of the `available` objects the successful grasp number `success_number` (from 1) brings to
  // the other bin; 0 is a drop on the way (a measured success all the same). At most `available`.
  std::function<int(int success_number, int available)> carried = [](int, int) { return 1; };

  const ScriptedLedger& ledger() const { return ledger_; }

  int bin_count() const override { return 2; }
  BinGeometry bin(int index) const override {
    BinGeometry b;
    b.center_x_m = index == 0 ? -0.1 : 0.1;
    return b;
  }
  OrthographicImage take_image(int index) override {
    ledger_.image_bins.push_back(index);
    time_s_ += time_costs.image_s;
    return image_of(index);
  }
  // With show_truth: the image take_image would return, without robot time or a ledger entry.
  std::optional<OrthographicImage> ground_truth_image(int index) override {
    if (!show_truth) return std::nullopt;
    return image_of(index);
  }
  bool show_truth = false;
  OrthographicImage image_of(int index) const {
    const BinGeometry b = bin(index);
    OrthographicImage image(camera.width_px, camera.height_px, camera.pixels_per_m, 0.22, 0.41,
                            {b.center_x_m, b.center_y_m, camera.camera_height_m, 0.0});
    const bool holds_objects = objects.at(static_cast<std::size_t>(index)) > 0;
    for (int v = 0; v < image.height(); ++v) {
      for (int u = 0; u < image.width(); ++u) {
        const bool block = holds_objects && std::abs(u - image.width() / 2) <= camera.block_half_side_px &&
                           std::abs(v - image.height() / 2) <= camera.block_half_side_px;
        image.at(u, v) = static_cast<float>(camera.camera_height_m - (block ? camera.block_height_m : 0.0));
      }
    }
    return image;
  }
  Outcome execute(const Action& action) override {
    Outcome outcome;
    if (refuse(action)) {
      ++ledger_.refused;
      outcome.refused_collision = true;
      return outcome;
    }
    outcome.robot_time_s = time_costs.cost_of(action.primitive);
    time_s_ += outcome.robot_time_s;
    if (!is_grasp(action.primitive)) {
      ++ledger_.shifts;
      return outcome;
    }
    ++ledger_.grasps;
    int& here = objects.at(static_cast<std::size_t>(action.bin));
    int& there = objects.at(static_cast<std::size_t>(1 - action.bin));
    const bool failed = fail(action);  // asked on every grasp: scripts may count the calls
    if (failed || here == 0) return outcome;
    outcome.reward = 1.0;
    ++ledger_.measured_successes;
    const int moved = std::clamp(carried(ledger_.measured_successes, here), 0, here);
    here -= moved;
    there += moved;
    ledger_.arrived += moved;
    outcome.objects_moved_to_other_bin = moved;
    return outcome;
  }
  double robot_time_s() const override { return time_s_; }
  const RobotTimeModel& time_model() const override { return time_costs; }

 private:
  ScriptedLedger ledger_;
  double time_s_ = 0.0;
};

}  // namespace pickahead::test
