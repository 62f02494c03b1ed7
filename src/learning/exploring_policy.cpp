#include "exploring_policy.hpp"

#include <numbers>

#include "elapsed_timer.hpp"
#include "pickahead/robot/action_height.hpp"
#include "pickahead/robot/gripper.hpp"

namespace pickahead::collection {

namespace {

// A uniformly random action in the bin whose fingers clear the walls (the robot refuses the others).
Action random_action(const OrthographicImage& image, const BinGeometry& bin, int bin_index, double shift_probability,
                     std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(-0.5, 0.5);
  std::bernoulli_distribution shift(shift_probability);
  std::uniform_int_distribution<int> grasp(0, grasp_primitive_count - 1), shift_kind(0, 1);
  Action action;
  for (int attempt = 0; attempt < 100; ++attempt) {
    action.bin = bin_index;
    action.primitive = shift(rng) ? primitive_from_index(grasp_primitive_count + shift_kind(rng))
                                  : primitive_from_index(grasp(rng));
    action.pose.x = bin.center_x_m + unit(rng) * bin.inner_size_x_m;
    action.pose.y = bin.center_y_m + unit(rng) * bin.inner_size_y_m;
    // Grasps are symmetric under a half turn, shifts are not.
    action.pose.a = unit(rng) * std::numbers::pi * (is_grasp(action.primitive) ? 1.0 : 2.0);
    action.pose.z = action_height(image, action.pose.x, action.pose.y, action.pose.a, action.primitive);
    if (!fingers_hit_wall(action, bin)) break;
  }
  return action;
}

// Restricts a learned policy's config to one primitive (a grasp opening or a shift direction), tried
// whatever M thinks of it (no shift or "empty" threshold), for the lifetime of this object.
class ExploringPrimitive {
 public:
  ExploringPrimitive(LearnedPolicyConfig& config, int primitive) : config_(config), saved_(config) {
    config_.only_primitive = primitive;
    config_.shift_below_grasp_reward = 0.0;
    config_.empty_below_reward = 0.0;
  }
  ~ExploringPrimitive() { config_ = saved_; }
  ExploringPrimitive(const ExploringPrimitive&) = delete;
  ExploringPrimitive& operator=(const ExploringPrimitive&) = delete;

 private:
  LearnedPolicyConfig& config_;
  const LearnedPolicyConfig saved_;
};

}  // namespace

std::optional<Choice> ExploringPolicy::decide(const Observation& observation, std::mt19937_64& rng) {
  // Workers: the others may have reached the target meanwhile; no action ends the episode. Each
  // worker's action in flight may still land, so a collection of W workers ends within W - 1 above it.
  if (actions_ >= config_.actions) return std::nullopt;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  last_was_random_ = unit(rng) < epsilon();
  last_explored_primitive_ = false;
  if (last_was_random_) {
    return Choice{random_action(observation.image, observation.bin_geometry, observation.bin,
                                config_.random_shift_probability, rng),
                  std::nullopt, std::nullopt};
  }
  const AddElapsed timer(policy_s_);
  // Drawn only when exploring is on, so that a collection without it draws as before.
  if (config_.primitive_epsilon > 0.0 && unit(rng) < config_.primitive_epsilon) {
    // Shifts too: a greedy M almost never shifts, so without this its shift channels learn nothing.
    std::uniform_int_distribution<int> primitive(0, primitive_count - 1);
    // The greedy policy itself, briefly restricted, so that its reward maps (cached per bin) serve both.
    const ExploringPrimitive restricted(greedy_.config(), primitive(rng));
    const std::optional<Choice> choice = greedy_.decide(observation, rng);
    if (choice) {
      last_explored_primitive_ = true;
      return choice;
    }
  }
  return greedy_.decide(observation, rng);
}

}  // namespace pickahead::collection
