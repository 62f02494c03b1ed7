#pragma once
// Prediction with uncertainty (paper III-C to III-E, eq. 2, 5, 7): the transition model T predicts the
// window after an action from N latent samples in one batched pass; the most probable prediction
// (z = 0) is patched into the image where it differs from the window before by more than the sensor
// noise ("leave alone what did not change"), the pixel variance is added to the cumulative variance
// Sigma^2, which a new measurement resets to zero. LibTorch-free header.

#include <cstdint>
#include <random>
#include <vector>

#include "pickahead/agent/acting_loop.hpp"
#include "pickahead/prediction/prediction_rule.hpp"
#include "pickahead/core/types.hpp"
#include "pickahead/image/orthographic_image.hpp"
#include "pickahead/models/transition_model_handle.hpp"

namespace pickahead {

// Which pixels of T's most probable window are patched into the state (apply) and scored as what the
// loop sees (eval transition). Defaults measured on 500 held-out pairs (models/transition.md): the
// camera's noise (0.8 mm) is not what limits the threshold, T's own error on unchanged pixels is.
struct TransitionPatchConfig {
  // A window pixel counts as changed, and is patched, when the most probable prediction differs from the
  // window before by more than this. At 2.4 mm (3 noise deviations) and 6 mm T still rewrote enough
  // unchanged pixels with its blur to be worse over the window than "nothing changes"; at 10 mm it is
  // better, while a removed or moved object (centimetres) is still patched. 0 patches every pixel the
  // prediction differs at.
  double change_threshold_m = 0.010;
  // sigma_s^2 of the pixels left alone: true sets it to 0 (they are the measured depths), false keeps
  // T's variance there. Zero puts sigma on what changes (Spearman of sigma with |error| 0.42 instead of
  // 0.16, within 1 sigma 0.74 instead of 0.83), at the price of a worse likelihood where T misses a change.
  bool zero_variance_where_unchanged = true;
  // Of the changed pixels only regions at least this many window pixels wide (2 mm each) are patched (a
  // morphological opening; 0 or 1: every changed pixel). T's blur at the edges of objects it leaves in
  // place changes thin lines by more than the threshold all over the window; an opening of 3 keeps a
  // removed or moved object and drops those lines, so that fewer of M's cells see a change.
  int min_change_width_px = 0;
};

// Morphological opening of a 64 x 64 window mask with a width x width square: only the pixels of squares
// that fit inside the mask stay (thin lines and specks go, wider regions keep their shape). Width <= 1:
// the mask. Throws std::invalid_argument for another size.
std::vector<std::uint8_t> opened_window_mask(const std::vector<std::uint8_t>& mask, int width);

struct TransitionPrediction {
  int samples = 0;                  // N, the most probable prediction included
  std::vector<float> most_probable; // [64 * 64] depth (m, 0 = no measurement): z = 0 (pix2pix: dropout off)
  std::vector<float> sample_depths; // [N, 64, 64] depth (m); sample 0 is the most probable
  // [64 * 64] sigma_s^2 in m^2 (eq. 5): the mean over the N - 1 random samples of (s_i - s')^2, computed
  // on T's values and scaled to meters (a pixel "no measurement" counts as the far end of the range).
  std::vector<float> variance_m2;
  // [64 * 64] 1 where the most probable prediction is patched (TransitionPatchConfig): it is measured and
  // the window before is not, or differs from it by more than the threshold.
  std::vector<std::uint8_t> changed;
  // [64 * 64] what the state's window becomes: most_probable where changed, the window before elsewhere.
  std::vector<float> patched;
  // [64 * 64] the variance added to Sigma^2: variance_m2, or 0 where unchanged (zero_variance_where_unchanged).
  std::vector<float> patched_variance_m2;
};

class TransitionPredictor {
 public:
  // `samples` = N (>= 2), the paper's 20 (IV-A); seed of the latent samples.
  TransitionPredictor(TransitionModelHandle model, int samples = 20, std::uint64_t seed = 0,
                      TransitionPatchConfig patch = {});

  const TransitionModelHandle& model() const { return model_; }
  int samples() const { return samples_; }
  const TransitionPatchConfig& patch_config() const { return patch_; }

  // window_depths: [64 * 64] depths (m) of the before window (transition_window in depths, i.e. crop_window
  // at action_window_pose over 0.128 m). Throws std::invalid_argument for another size.
  TransitionPrediction predict(const std::vector<float>& window_depths, Primitive primitive, double reward);
  // Several windows in one batched pass of T (the planner's levels); the same as predict() on each, up to
  // the latent samples drawn.
  struct WindowRequest {
    const std::vector<float>* window_depths = nullptr;
    Primitive primitive = Primitive::grasp_025;
    double reward = 0.0;
  };
  // samples: N of this call (>= 2; 0: the predictor's), e.g. fewer where only the most probable window matters.
  std::vector<TransitionPrediction> predict_batch(const std::vector<WindowRequest>& requests, int samples = 0);

  // Predicts the window of `action` in state.image with `reward` (measured, or M's estimate) and patches
  // it in (eq. 2): the most probable window replaces the image where it changed (prediction.changed:
  // every other image pixel keeps its value bit for bit); prediction.patched_variance_m2 is added to
  // Sigma^2 (eq. 7; an empty Sigma^2 counts as zero). The state becomes a predicted one, one step further
  // from its image. Returns the window prediction.
  TransitionPrediction apply(Observation& state, const Action& action, double reward);
  // apply() on several states in one batched pass of T.
  struct StateRequest {
    Observation* state = nullptr;
    Action action;
    double reward = 0.0;
  };
  std::vector<TransitionPrediction> apply_batch(const std::vector<StateRequest>& requests, int samples = 0);

 private:
  TransitionModelHandle model_;
  int samples_;
  TransitionPatchConfig patch_;
  std::mt19937_64 rng_;
};

// The acting loop's predictor: every next state from T, as the PredictionRule allows.
class TransitionStatePredictor final : public ObservationPredictor {
 public:
  TransitionStatePredictor(TransitionPredictor& predictor, PredictionRule rule) : predictor_(predictor), rule_(rule) {}
  std::optional<Observation> predict(const Observation& before, const Choice& choice, const Outcome& outcome) override;
  // The window prediction of the last predict() that predicted.
  const TransitionPrediction& last_prediction() const { return last_; }

 private:
  TransitionPredictor& predictor_;
  PredictionRule rule_;
  TransitionPrediction last_;
};

}  // namespace pickahead
