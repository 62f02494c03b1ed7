#pragma once
// Acting several times per image for a random number of actions (the grasp-rate-over-step experiment,
// grasp_rate_vs_step.hpp): a decorator of any ObservationPredictor. LibTorch-free.

#include <cstdint>
#include <optional>
#include <random>

#include "pickahead/agent/acting_loop.hpp"

namespace pickahead {

// An ObservationPredictor that predicts with `inner` for at most H actions after each measured image,
// H drawn uniformly from [min_horizon, max_horizon] at the first action on each measured state; after
// the action on the state with t = H it predicts nothing, so that the loop takes an image.
class RandomHorizonPredictor final : public ObservationPredictor {
 public:
  // Throws std::invalid_argument for min_horizon < 0 or max_horizon < min_horizon.
  RandomHorizonPredictor(ObservationPredictor& inner, int min_horizon, int max_horizon, std::uint64_t seed);
  std::optional<Observation> predict(const Observation& before, const Choice& choice, const Outcome& outcome) override;
  int horizon() const { return horizon_; }  // H of the current image (0 before the first)

 private:
  ObservationPredictor& inner_;
  std::uniform_int_distribution<int> draw_;
  std::mt19937_64 rng_;
  int horizon_ = 0;
};

}  // namespace pickahead
