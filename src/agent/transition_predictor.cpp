#include "pickahead/agent/transition_predictor.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "pickahead/models/model_input.hpp"

namespace pickahead {

namespace {
constexpr std::size_t window_values = transition_window_px * transition_window_px;
}  // namespace

TransitionPredictor::TransitionPredictor(TransitionModelHandle model, int samples, std::uint64_t seed,
                                         TransitionPatchConfig patch)
    : model_(std::move(model)), samples_(samples), patch_(patch), rng_(seed) {
  if (model_.empty()) throw std::invalid_argument("TransitionPredictor: no transition model");
  if (samples_ < 2) throw std::invalid_argument("TransitionPredictor: samples = " + std::to_string(samples) + " < 2");
  if (!(patch_.change_threshold_m >= 0.0)) {
    throw std::invalid_argument("TransitionPredictor: change_threshold_m = " + std::to_string(patch_.change_threshold_m) +
                                " must be >= 0");
  }
}

TransitionPrediction TransitionPredictor::predict(const std::vector<float>& window_depths, Primitive primitive,
                                                  double reward) {
  if (window_depths.size() != window_values) {
    throw std::invalid_argument("TransitionPredictor::predict: window has " + std::to_string(window_depths.size()) +
                                " values, expected 64 x 64");
  }
  const TransitionModelConfig& config = model_.config();
  std::vector<float> before = window_depths;
  to_transition_values(before, config);
  const auto n = static_cast<std::size_t>(samples_);

  const auto batch_of = [&](std::size_t count) {
    TransitionBatch batch;
    batch.before.reserve(count * window_values);
    for (std::size_t i = 0; i < count; ++i) batch.before.insert(batch.before.end(), before.begin(), before.end());
    batch.primitive.assign(count, index_of(primitive));
    batch.reward.assign(count, static_cast<float>(reward));
    return batch;
  };
  std::vector<float> values;  // [N, 64, 64]
  if (config.uses_latent()) {
    // One pass: z_0 = 0 (the mode of the prior), z_1..N-1 ~ N(0, I).
    TransitionBatch batch = batch_of(n);
    batch.z.assign(n * static_cast<std::size_t>(config.latent_size), 0.0f);
    std::normal_distribution<float> normal(0.0f, 1.0f);
    for (std::size_t k = static_cast<std::size_t>(config.latent_size); k < batch.z.size(); ++k) batch.z[k] = normal(rng_);
    values = model_.generate(batch);
  } else {
    // Pix2Pix: the most probable prediction without dropout, N - 1 samples with dropout in one pass.
    values = model_.generate(batch_of(1));
    TransitionBatch samples = batch_of(n - 1);
    samples.keep_dropout = true;
    const std::vector<float> sampled = model_.generate(samples);
    values.insert(values.end(), sampled.begin(), sampled.end());
  }

  TransitionPrediction out;
  out.samples = samples_;
  out.variance_m2.assign(window_values, 0.0f);
  const double value_to_m = 0.5 * (config.depth_max_m - config.depth_min_m);
  const double scale = value_to_m * value_to_m / static_cast<double>(n - 1);
  for (std::size_t i = 1; i < n; ++i) {
    for (std::size_t p = 0; p < window_values; ++p) {
      const float d = values[i * window_values + p] - values[p];
      out.variance_m2[p] += static_cast<float>(scale * d * d);
    }
  }
  to_depths(values, config);
  out.most_probable.assign(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(window_values));
  out.sample_depths = std::move(values);

  // Leave alone what did not change. A predicted "no measurement" is never patched: bilinear patching
  // would blend it with 0, and the old depth is the better guess.
  out.changed.assign(window_values, 0);
  out.patched = window_depths;
  out.patched_variance_m2 = out.variance_m2;
  for (std::size_t p = 0; p < window_values; ++p) {
    const float predicted = out.most_probable[p];
    const float old = window_depths[p];
    const bool changed = predicted > 0.0f && (old <= 0.0f || std::abs(predicted - old) > patch_.change_threshold_m);
    out.changed[p] = changed ? 1 : 0;
    if (changed) out.patched[p] = predicted;
    else if (patch_.zero_variance_where_unchanged) out.patched_variance_m2[p] = 0.0f;
  }
  return out;
}

TransitionPrediction TransitionPredictor::apply(Observation& state, const Action& action, double reward) {
  if (state.variance_m2.empty()) state.variance_m2.assign(state.image.data().size(), 0.0f);
  if (state.variance_m2.size() != state.image.data().size()) {
    throw std::invalid_argument("TransitionPredictor::apply: the state's variance has " +
                                std::to_string(state.variance_m2.size()) + " pixels, its image " +
                                std::to_string(state.image.data().size()));
  }
  const WindowPose pose = action_window_pose(state.image, action.pose);
  const std::vector<float> window =
      crop_window(state.image, pose, transition_window_side_m, transition_window_px);
  TransitionPrediction prediction = predict(window, action.primitive, reward);
  patch_window(state.image, state.image.data(), pose, transition_window_side_m, transition_window_px,
               prediction.most_probable, PatchMode::replace, &prediction.changed);
  patch_window(state.image, state.variance_m2, pose, transition_window_side_m, transition_window_px,
               prediction.patched_variance_m2, PatchMode::add);
  state.source = ImageSource::predicted;
  ++state.steps_since_image;
  return prediction;
}

std::optional<Observation> TransitionStatePredictor::predict(const Observation& before, const Choice& choice,
                                                            const Outcome& outcome) {
  if (!rule_.predicts_after(before, choice, outcome)) return std::nullopt;
  const double reward = rule_.reward_condition(choice, outcome);
  Observation after = before;
  last_ = predictor_.apply(after, choice.action, reward);
  return after;
}

}  // namespace pickahead
