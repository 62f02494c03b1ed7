#include "pickahead/experiments/random_horizon.hpp"

#include <stdexcept>
#include <string>

namespace pickahead {

RandomHorizonPredictor::RandomHorizonPredictor(ObservationPredictor& inner, int min_horizon, int max_horizon,
                                               std::uint64_t seed)
    : inner_(inner), rng_(seed) {
  if (min_horizon < 0 || max_horizon < min_horizon) {
    throw std::invalid_argument("RandomHorizonPredictor: horizons " + std::to_string(min_horizon) + " - " +
                                std::to_string(max_horizon) + " (expected 0 <= min <= max)");
  }
  draw_ = std::uniform_int_distribution<int>(min_horizon, max_horizon);
}

std::optional<Observation> RandomHorizonPredictor::predict(const Observation& before, const Choice& choice,
                                                           const Outcome& outcome) {
  // The first action on a measured state starts its image's horizon (the loop may take images of its
  // own accord too, e.g. when the policy finds nothing on a predicted state).
  if (before.is_measured()) horizon_ = draw_(rng_);
  if (before.steps_since_image >= horizon_) return std::nullopt;
  return inner_.predict(before, choice, outcome);
}

}  // namespace pickahead
