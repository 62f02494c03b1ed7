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
  return std::move(predict_batch({{&window_depths, primitive, reward}}).front());
}

std::vector<TransitionPrediction> TransitionPredictor::predict_batch(const std::vector<WindowRequest>& requests) {
  for (const WindowRequest& r : requests) {
    if (r.window_depths == nullptr || r.window_depths->size() != window_values) {
      throw std::invalid_argument("TransitionPredictor::predict: window has " +
                                  std::to_string(r.window_depths ? r.window_depths->size() : 0) +
                                  " values, expected 64 x 64");
    }
  }
  if (requests.empty()) return {};
  const TransitionModelConfig& config = model_.config();
  const auto n = static_cast<std::size_t>(samples_);
  std::vector<std::vector<float>> before;
  for (const WindowRequest& r : requests) {
    before.push_back(*r.window_depths);
    to_transition_values(before.back(), config);
  }
  // `copies` of each request's window, request after request.
  const auto batch_of = [&](std::size_t copies) {
    TransitionBatch batch;
    batch.before.reserve(requests.size() * copies * window_values);
    for (std::size_t k = 0; k < requests.size(); ++k) {
      for (std::size_t i = 0; i < copies; ++i) {
        batch.before.insert(batch.before.end(), before[k].begin(), before[k].end());
        batch.primitive.push_back(index_of(requests[k].primitive));
        batch.reward.push_back(static_cast<float>(requests[k].reward));
      }
    }
    return batch;
  };
  // [requests, N, 64, 64]: per request its most probable prediction first, then N - 1 samples.
  std::vector<float> values;
  if (config.uses_latent()) {
    // One pass: z_0 = 0 (the mode of the prior), z_1..N-1 ~ N(0, I), for every request.
    TransitionBatch batch = batch_of(n);
    const auto latent = static_cast<std::size_t>(config.latent_size);
    batch.z.assign(requests.size() * n * latent, 0.0f);
    std::normal_distribution<float> normal(0.0f, 1.0f);
    for (std::size_t k = 0; k < requests.size(); ++k) {
      for (std::size_t i = 1; i < n; ++i) {
        for (std::size_t j = 0; j < latent; ++j) batch.z[(k * n + i) * latent + j] = normal(rng_);
      }
    }
    values = model_.generate(batch);
  } else {
    // Pix2Pix: the most probable predictions without dropout, N - 1 samples each with dropout.
    const std::vector<float> modes = model_.generate(batch_of(1));
    TransitionBatch samples = batch_of(n - 1);
    samples.keep_dropout = true;
    const std::vector<float> sampled = model_.generate(samples);
    values.reserve(requests.size() * n * window_values);
    for (std::size_t k = 0; k < requests.size(); ++k) {
      const auto mode = modes.begin() + static_cast<std::ptrdiff_t>(k * window_values);
      values.insert(values.end(), mode, mode + static_cast<std::ptrdiff_t>(window_values));
      const auto first = sampled.begin() + static_cast<std::ptrdiff_t>(k * (n - 1) * window_values);
      values.insert(values.end(), first, first + static_cast<std::ptrdiff_t>((n - 1) * window_values));
    }
  }

  std::vector<TransitionPrediction> predictions;
  const double value_to_m = 0.5 * (config.depth_max_m - config.depth_min_m);
  const double scale = value_to_m * value_to_m / static_cast<double>(n - 1);
  for (std::size_t k = 0; k < requests.size(); ++k) {
    const std::vector<float>& window_depths = *requests[k].window_depths;
    std::vector<float> own(values.begin() + static_cast<std::ptrdiff_t>(k * n * window_values),
                           values.begin() + static_cast<std::ptrdiff_t>((k + 1) * n * window_values));
    TransitionPrediction out;
    out.samples = samples_;
    out.variance_m2.assign(window_values, 0.0f);
    for (std::size_t i = 1; i < n; ++i) {
      for (std::size_t p = 0; p < window_values; ++p) {
        const float d = own[i * window_values + p] - own[p];
        out.variance_m2[p] += static_cast<float>(scale * d * d);
      }
    }
    to_depths(own, config);
    out.most_probable.assign(own.begin(), own.begin() + static_cast<std::ptrdiff_t>(window_values));
    out.sample_depths = std::move(own);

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
    predictions.push_back(std::move(out));
  }
  return predictions;
}

TransitionPrediction TransitionPredictor::apply(Observation& state, const Action& action, double reward) {
  return std::move(apply_batch({{&state, action, reward}}).front());
}

std::vector<TransitionPrediction> TransitionPredictor::apply_batch(const std::vector<StateRequest>& requests) {
  std::vector<WindowPose> poses;
  std::vector<std::vector<float>> windows;
  for (const StateRequest& r : requests) {
    Observation& state = *r.state;
    if (state.variance_m2.empty()) state.variance_m2.assign(state.image.data().size(), 0.0f);
    if (state.variance_m2.size() != state.image.data().size()) {
      throw std::invalid_argument("TransitionPredictor::apply: the state's variance has " +
                                  std::to_string(state.variance_m2.size()) + " pixels, its image " +
                                  std::to_string(state.image.data().size()));
    }
    poses.push_back(action_window_pose(state.image, r.action.pose));
    windows.push_back(crop_window(state.image, poses.back(), transition_window_side_m, transition_window_px));
  }
  std::vector<WindowRequest> window_requests;
  for (std::size_t k = 0; k < requests.size(); ++k) {
    window_requests.push_back({&windows[k], requests[k].action.primitive, requests[k].reward});
  }
  std::vector<TransitionPrediction> predictions = predict_batch(window_requests);
  for (std::size_t k = 0; k < requests.size(); ++k) {
    Observation& state = *requests[k].state;
    TransitionPrediction& prediction = predictions[k];
    patch_window(state.image, state.image.data(), poses[k], transition_window_side_m, transition_window_px,
                 prediction.most_probable, PatchMode::replace, &prediction.changed);
    patch_window(state.image, state.variance_m2, poses[k], transition_window_side_m, transition_window_px,
                 prediction.patched_variance_m2, PatchMode::add);
    state.source = ImageSource::predicted;
    ++state.steps_since_image;
  }
  return predictions;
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
