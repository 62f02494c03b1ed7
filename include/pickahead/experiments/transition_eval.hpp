#pragma once
// The image-prediction experiment (paper IV-A, Fig. 5; docs/transition.md, "Evaluation"): transition
// models against the baselines on held-out pairs.
// Every predictor sees the same before windows, primitives and rewards; errors and calibration come from
// TransitionMetricsAccumulator; the picture grid from transition_grid. LibTorch-free header (the models
// run through TransitionPredictor).

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pickahead/prediction/transition_predictor.hpp"
#include "pickahead/experiments/transition_metrics.hpp"
#include "pickahead/image/transition_grid.hpp"
#include "pickahead/learning/transition_pairs.hpp"
#include "pickahead/models/transition_model_handle.hpp"

namespace pickahead {

struct TransitionEvalConfig {
  int samples = 20;          // N of eq. 5
  int max_pairs = 0;         // evaluate at most this many held-out pairs (0 = all), spread evenly
  int grid_examples = 8;     // rows of the picture grid (successful grasps first, then failures and shifts)
  std::uint64_t seed = 0;    // of the latent samples
  TransitionMetricsConfig metrics;
  // Each model is scored twice: its raw most probable window and variance, and what the acting loop
  // patches into the state (TransitionPrediction::patched, patched_variance_m2) under this rule.
  TransitionPatchConfig patch;
  // Optional: after each evaluated pair (done, of total), for a progress line.
  std::function<void(std::size_t, std::size_t)> on_pair;
};

struct NamedTransitionModel {
  std::string name;  // e.g. "bicycle"
  TransitionModelHandle model;
};

struct TransitionEvalResult {
  std::size_t pairs = 0;
  // per model "NAME" (raw) and "NAME patched" (what the loop patches), then "nothing changes", "object removed"
  std::vector<std::string> names;
  std::vector<TransitionMetricsReport> reports; // per name
  std::vector<double> ms_per_prediction;        // per name: wall time of one window prediction (N samples)
  TransitionGrid grid;
  double grid_sigma_max_m = 0.0;                // sigma shown red in the grid (99th percentile of its sigmas)

  // {"pairs": n, "models": {name: to_json(report) + "ms_per_prediction"}}
  nlohmann::json to_json() const;
};

// `held_out`: pairs in T's values (transition_pairs_from_dataset), never seen in training.
TransitionEvalResult evaluate_transition_models(const TransitionPairs& held_out,
                                                const std::vector<NamedTransitionModel>& models,
                                                const TransitionEvalConfig& config = {});

// The held-out pairs of a trained model: the validation episodes of its training run (validation_fraction
// and seed from its metadata, split_by_episode over the dataset's pairs). Throws std::runtime_error when
// the models were trained with different splits (then no common held-out set exists) or without one.
TransitionPairs held_out_pairs(const TransitionPairs& all_pairs, const std::vector<NamedTransitionModel>& models);

}  // namespace pickahead
