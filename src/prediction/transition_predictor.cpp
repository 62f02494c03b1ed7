#include "pickahead/prediction/transition_predictor.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "pickahead/models/model_input.hpp"

namespace pickahead {

namespace {

constexpr std::size_t window_values = transition_window_px * transition_window_px;
// Windows per generator call: a plan's levels of up to 1620 windows in one call took 4.5 s for T over a
// depth-4 tree, in calls of this size 2.0 s (BM_Plan/4/3/0; the activations of a huge batch no longer fit
// the caches).
constexpr int max_windows_per_call = 160;

// model.generate(batch), max_windows_per_call windows at a time.
std::vector<float> generate_in_chunks(const TransitionModelHandle& model, const TransitionBatch& batch) {
  if (batch.count() <= max_windows_per_call) return model.generate(batch);
  const std::size_t latent = batch.z.empty() ? 0 : batch.z.size() / static_cast<std::size_t>(batch.count());
  std::vector<float> values;
  values.reserve(batch.before.size());
  for (int first = 0; first < batch.count(); first += max_windows_per_call) {
    const auto begin = static_cast<std::size_t>(first);
    const auto end = static_cast<std::size_t>(std::min(batch.count(), first + max_windows_per_call));
    TransitionBatch chunk;
    chunk.keep_dropout = batch.keep_dropout;
    const auto slice = [&](const auto& all, std::size_t per_window) {
      return std::vector(all.begin() + static_cast<std::ptrdiff_t>(begin * per_window),
                         all.begin() + static_cast<std::ptrdiff_t>(end * per_window));
    };
    chunk.before = slice(batch.before, window_values);
    chunk.primitive = slice(batch.primitive, 1);
    chunk.reward = slice(batch.reward, 1);
    if (latent > 0) chunk.z = slice(batch.z, latent);
    const std::vector<float> out = model.generate(chunk);
    values.insert(values.end(), out.begin(), out.end());
  }
  return values;
}

}  // namespace

std::vector<std::uint8_t> opened_window_mask(const std::vector<std::uint8_t>& mask, int width) {
  if (mask.size() != window_values) {
    throw std::invalid_argument("opened_window_mask: mask has " + std::to_string(mask.size()) + " values, expected 64 x 64");
  }
  if (width <= 1) return mask;
  const int n = transition_window_px, lo = -(width - 1) / 2, hi = width / 2;
  const auto at = [&](const std::vector<std::uint8_t>& m, int u, int v) {
    return u >= 0 && v >= 0 && u < n && v < n && m[static_cast<std::size_t>(v * n + u)] != 0;
  };
  std::vector<std::uint8_t> eroded(mask.size(), 0), opened(mask.size(), 0);
  for (int v = 0; v < n; ++v) {
    for (int u = 0; u < n; ++u) {
      bool all = true;
      for (int dv = lo; dv <= hi && all; ++dv) {
        for (int du = lo; du <= hi && all; ++du) all = at(mask, u + du, v + dv);
      }
      eroded[static_cast<std::size_t>(v * n + u)] = all ? 1 : 0;
    }
  }
  // Dilation with the reflected square: every pixel of a square that fit inside the mask.
  for (int v = 0; v < n; ++v) {
    for (int u = 0; u < n; ++u) {
      if (!eroded[static_cast<std::size_t>(v * n + u)]) continue;
      for (int dv = lo; dv <= hi; ++dv) {
        for (int du = lo; du <= hi; ++du) {
          if (u + du >= 0 && v + dv >= 0 && u + du < n && v + dv < n) opened[static_cast<std::size_t>((v + dv) * n + u + du)] = 1;
        }
      }
    }
  }
  return opened;
}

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

std::vector<TransitionPrediction> TransitionPredictor::predict_batch(const std::vector<WindowRequest>& requests,
                                                                   int samples) {
  if (samples == 0) samples = samples_;
  if (samples < 2) {
    throw std::invalid_argument("TransitionPredictor::predict_batch: samples = " + std::to_string(samples) + " < 2");
  }
  for (const WindowRequest& r : requests) {
    if (r.window_depths == nullptr || r.window_depths->size() != window_values) {
      throw std::invalid_argument("TransitionPredictor::predict: window has " +
                                  std::to_string(r.window_depths ? r.window_depths->size() : 0) +
                                  " values, expected 64 x 64");
    }
  }
  if (requests.empty()) return {};
  const TransitionModelConfig& config = model_.config();
  const auto n = static_cast<std::size_t>(samples);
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
    values = generate_in_chunks(model_, batch);
  } else {
    // Pix2Pix: the most probable predictions without dropout, N - 1 samples each with dropout.
    const std::vector<float> modes = generate_in_chunks(model_, batch_of(1));
    TransitionBatch samples = batch_of(n - 1);
    samples.keep_dropout = true;
    const std::vector<float> sampled = generate_in_chunks(model_, samples);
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
    out.samples = samples;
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
      out.changed[p] = predicted > 0.0f && (old <= 0.0f || std::abs(predicted - old) > patch_.change_threshold_m) ? 1 : 0;
    }
    if (patch_.min_change_width_px > 1) out.changed = opened_window_mask(out.changed, patch_.min_change_width_px);
    for (std::size_t p = 0; p < window_values; ++p) {
      if (out.changed[p]) out.patched[p] = out.most_probable[p];
      else if (patch_.zero_variance_where_unchanged) out.patched_variance_m2[p] = 0.0f;
    }
    predictions.push_back(std::move(out));
  }
  return predictions;
}

TransitionPrediction TransitionPredictor::apply(Observation& state, const Action& action, double reward) {
  return std::move(apply_batch({{&state, action, reward}}).front());
}

std::vector<TransitionPrediction> TransitionPredictor::apply_batch(const std::vector<StateRequest>& requests,
                                                                 int samples) {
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
  std::vector<TransitionPrediction> predictions = predict_batch(window_requests, samples);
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
