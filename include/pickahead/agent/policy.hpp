#pragma once
// Policies map an observation of a bin (a measured or predicted depth image, with its uncertainty) to
// the next action. The baselines here need no learning; the learned ones are in learned_policy.hpp, and
// policy_registry.hpp makes any of them by name.

#include <memory>
#include <optional>
#include <random>
#include <string>

#include "pickahead/agent/observation.hpp"
#include "pickahead/core/types.hpp"
#include "pickahead/image/orthographic_image.hpp"
#include "pickahead/robot/action_height.hpp"
#include "pickahead/robot/robot.hpp"

namespace pickahead {

// A policy's decision: the action (z from the image) and what the policy expects of it.
struct Choice {
  Action action;
  std::optional<double> estimated_reward;  // psi of the action, when the policy estimates one
  // sigma_a (eq. 6) of that estimate: from the observation's variance, 0 on a measured image
  std::optional<double> estimated_sigma;
};

class Policy {
 public:
  virtual ~Policy() = default;
  virtual std::string name() const = 0;
  // The next action in the observed bin, or nothing when the policy thinks the bin is empty.
  virtual std::optional<Choice> decide(const Observation& observation, std::mt19937_64& rng) = 0;
  // What became of an executed action (chosen by this policy or not); policies with memory use it.
  virtual void observe(const Action& /*action*/, const Outcome& /*outcome*/) {}
  // A new scene: forget what was observed.
  virtual void reset() {}

  // decide() on a measured image of bin `bin_index`: the action only.
  std::optional<Action> choose(const OrthographicImage& image, const BinGeometry& bin, int bin_index,
                               std::mt19937_64& rng);
};

// True when nothing inside the bin's inner area rises more than `min_object_height_m` above the floor
// (missing pixels are ignored).
bool bin_looks_empty(const OrthographicImage& image, const BinGeometry& bin, double min_object_height_m = 0.006);

// The paper's Random row: x, y uniform over the bin's inner area, yaw uniform, one of the four grasps.
class RandomPolicy final : public Policy {
 public:
  std::string name() const override { return "random"; }
  std::optional<Choice> decide(const Observation& observation, std::mt19937_64& rng) override;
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
  std::optional<Choice> decide(const Observation& observation, std::mt19937_64& rng) override;

 private:
  HeuristicConfig config_;
};

}  // namespace pickahead
