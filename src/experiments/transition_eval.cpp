#include "pickahead/experiments/transition_eval.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "pickahead/prediction/transition_predictor.hpp"
#include "pickahead/learning/training_set.hpp"

namespace pickahead {

namespace {

// A window of T's values in depths (m).
std::vector<float> in_depths(std::vector<float> window, const TransitionModelConfig& config) {
  to_depths(window, config);
  return window;
}

}  // namespace

nlohmann::json TransitionEvalResult::to_json() const {
  nlohmann::json models = nlohmann::json::object();
  for (std::size_t k = 0; k < names.size(); ++k) {
    nlohmann::json m = pickahead::to_json(reports[k]);
    m["ms_per_prediction"] = ms_per_prediction[k];
    models[names[k]] = m;
  }
  return {{"pairs", pairs}, {"models", models}, {"grid_sigma_max_mm", 1000.0 * grid_sigma_max_m}};
}

TransitionEvalResult evaluate_transition_models(const TransitionPairs& held_out, const std::vector<NamedTransitionModel>& models,
                                                const TransitionEvalConfig& config) {
  if (held_out.size() == 0) throw std::invalid_argument("evaluate_transition_models: no held-out pairs");
  if (models.empty()) throw std::invalid_argument("evaluate_transition_models: no models");
  const TransitionModelConfig& value_range = models.front().model.config();  // all share the camera's range
  std::vector<std::size_t> indices;
  const std::size_t n = config.max_pairs > 0 ? std::min<std::size_t>(held_out.size(), static_cast<std::size_t>(config.max_pairs))
                                             : held_out.size();
  for (std::size_t k = 0; k < n; ++k) indices.push_back(k * held_out.size() / n);

  TransitionEvalResult result;
  result.pairs = n;
  for (const auto& m : models) {
    result.names.push_back(m.name);
    result.names.push_back(m.name + " patched");
  }
  result.names.push_back("nothing changes");
  result.names.push_back("object removed");
  std::vector<TransitionMetricsAccumulator> accumulators(result.names.size(), TransitionMetricsAccumulator(config.metrics));
  std::vector<double> seconds(result.names.size(), 0.0);
  std::vector<TransitionPredictor> predictors;
  for (const auto& m : models) predictors.emplace_back(m.model, config.samples, config.seed, config.patch);

  const std::vector<std::size_t> rows = representative_pairs(held_out, config.grid_examples);
  std::vector<TransitionGridExample> examples;
  // Wall time per predictor; a model's two rows share one prediction.
  const auto timed = [&](std::size_t k, auto&& predict) {
    const auto start = std::chrono::steady_clock::now();
    auto out = predict();
    seconds[k] += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return out;
  };
  const auto evaluate = [&](std::size_t i, TransitionGridExample* example) {
    const std::vector<float> before = in_depths(held_out.before_window(i), value_range);
    const std::vector<float> after = in_depths(held_out.after_window(i), value_range);
    const auto primitive = static_cast<Primitive>(held_out.primitive[i]);
    const double reward = held_out.reward[i];
    std::vector<PredictorOutput> outputs;
    for (std::size_t k = 0; k < predictors.size(); ++k) {
      const TransitionPrediction p = timed(2 * k, [&] { return predictors[k].predict(before, primitive, reward); });
      outputs.push_back({p.most_probable, p.variance_m2});
      outputs.push_back({p.patched, p.patched_variance_m2});
    }
    outputs.push_back({before, {}});
    outputs.push_back({timed(2 * predictors.size() + 1, [&] {
                         return object_removed_prediction(before, transition_window_px, transition_window_side_m,
                                                          primitive, reward);
                       }),
                       {}});
    if (example != nullptr) {
      *example = {before, after, outputs};
      return;
    }
    for (std::size_t k = 0; k < outputs.size(); ++k) {
      accumulators[k].add(before, after, outputs[k].prediction_m, outputs[k].variance_m2, primitive, reward);
    }
  };
  for (std::size_t done = 0; done < indices.size(); ++done) {
    evaluate(indices[done], nullptr);
    if (config.on_pair) config.on_pair(done + 1, indices.size());
  }
  for (const std::size_t i : rows) {
    TransitionGridExample example;
    evaluate(i, &example);
    examples.push_back(std::move(example));
  }
  for (std::size_t k = 0; k < predictors.size(); ++k) seconds[2 * k + 1] = seconds[2 * k];
  for (std::size_t k = 0; k < result.names.size(); ++k) {
    result.reports.push_back(accumulators[k].result());
    result.ms_per_prediction.push_back(1000.0 * seconds[k] / static_cast<double>(n + rows.size()));
  }
  if (!examples.empty()) {
    // One sigma scale for the grid, at the 99th percentile of all sigmas shown: a few extreme pixels
    // (window corners outside the image) would otherwise leave everything else dark blue.
    std::vector<float> sigmas;
    for (const auto& e : examples) {
      for (const auto& o : e.outputs) {
        for (const float v : o.variance_m2) sigmas.push_back(std::sqrt(v));
      }
    }
    TransitionGridOptions options;
    if (!sigmas.empty()) {
      const auto k = static_cast<std::ptrdiff_t>(0.99 * static_cast<double>(sigmas.size() - 1));
      std::nth_element(sigmas.begin(), sigmas.begin() + k, sigmas.end());
      if (sigmas[static_cast<std::size_t>(k)] > 0.0f) options.sigma_max_m = sigmas[static_cast<std::size_t>(k)];
    }
    result.grid = transition_grid(examples, result.names, options);
    result.grid_sigma_max_m = options.sigma_max_m.value_or(0.0);
  }
  return result;
}

TransitionPairs held_out_pairs(const TransitionPairs& all_pairs, const std::vector<NamedTransitionModel>& models) {
  if (models.empty()) throw std::invalid_argument("held_out_pairs: no models");
  nlohmann::json split;
  for (const auto& m : models) {
    const nlohmann::json& extra = m.model.metadata().extra;
    if (!extra.contains("training_config")) {
      throw std::runtime_error(m.name + ": the model's metadata has no training_config: its held-out pairs are unknown");
    }
    const nlohmann::json& t = extra.at("training_config");
    const nlohmann::json this_split{{"validation_fraction", t.at("validation_fraction")}, {"seed", t.at("seed")}};
    if (split.is_null()) split = this_split;
    if (this_split != split) {
      throw std::runtime_error("the models were trained with different validation splits (" + split.dump() + " vs " +
                               this_split.dump() + " for " + m.name + "): no common held-out set");
    }
  }
  const double fraction = split.at("validation_fraction").get<double>();
  if (fraction <= 0.0) throw std::runtime_error("the models were trained without a validation split");
  const EpisodeSplit s = split_by_episode(all_pairs.episode, fraction, split.at("seed").get<std::uint64_t>());
  return all_pairs.subset(s.validation);
}

}  // namespace pickahead
