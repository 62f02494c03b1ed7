#pragma once
// Policies map a depth image of a bin to the next action. The baselines here need no learning.

#include <memory>
#include <optional>
#include <random>
#include <string>

#include "pickahead/core/types.hpp"
#include "pickahead/image/orthographic_image.hpp"
#include "pickahead/robot/action_height.hpp"
#include "pickahead/robot/robot.hpp"

namespace pickahead {

class Policy {
 public:
  virtual ~Policy() = default;
  virtual std::string name() const = 0;
  // The next action in `bin` seen in `image` (z from the image), or nothing when the policy thinks the
  // bin is empty.
  virtual std::optional<Action> choose(const OrthographicImage& image, const BinGeometry& bin, int bin_index,
                                       std::mt19937_64& rng) = 0;
  // What became of an executed action (chosen by this policy or not); policies with memory use it.
  virtual void observe(const Action& /*action*/, const Outcome& /*outcome*/) {}
  // A new scene: forget what was observed.
  virtual void reset() {}
  // The reward the policy expected of its last chosen action, when it estimates one.
  virtual std::optional<double> last_estimated_reward() const { return std::nullopt; }
};

// True when nothing inside the bin's inner area rises more than `min_object_height_m` above the floor
// (missing pixels are ignored).
bool bin_looks_empty(const OrthographicImage& image, const BinGeometry& bin, double min_object_height_m = 0.006);

// The paper's Random row: x, y uniform over the bin's inner area, yaw uniform, one of the four grasps.
class RandomPolicy final : public Policy {
 public:
  std::string name() const override { return "random"; }
  std::optional<Action> choose(const OrthographicImage& image, const BinGeometry& bin, int bin_index,
                               std::mt19937_64& rng) override;
};

// A depth-image grasp heuristic a practitioner would write: find the top faces of objects (connected
// regions near a local maximum of height), grasp the highest one across its narrow side with the
// smallest opening that clears it, and check that both jaws can reach down beside it.
struct HeuristicConfig {
  double face_tolerance_m = 0.006;    // pixels this close to a face's top height belong to the face
  double min_object_height_m = 0.006; // lower is the floor
  double jaw_clearance_m = 0.01;      // free space wanted between the object and each finger
  double min_grip_depth_m = 0.008;    // the fingers must reach this far below the face's top
  int max_candidates = 24;
  double grid_m = 0.002;              // the heuristic works on a coarser grid than the camera's
};

class HeuristicPolicy final : public Policy {
 public:
  explicit HeuristicPolicy(HeuristicConfig config = {}) : config_(config) {}
  std::string name() const override { return "heuristic"; }
  std::optional<Action> choose(const OrthographicImage& image, const BinGeometry& bin, int bin_index,
                               std::mt19937_64& rng) override;

 private:
  HeuristicConfig config_;
};

// "random" or "heuristic"; throws std::invalid_argument naming the value for anything else.
std::unique_ptr<Policy> make_baseline_policy(const std::string& name);

}  // namespace pickahead
