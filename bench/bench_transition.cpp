// Cost of one prediction of the transition model (agent/transition_predictor.hpp): N latent samples of a
// 64 x 64 window in one batched pass, sigma_s^2 (eq. 5), and patching the window and the variance into
// the bin image (eq. 2, 7). With models/transition-bicycle.pt when it exists (else the default
// architecture, freshly initialised: the same cost). Arg: N.
// BM_TransitionGenerator: the generator alone on a batch of N (nearly all of the above).
// BM_PredictionStep: one whole step of the predict-instead-of-measure loop (docs/transition.md,
// "Prediction with uncertainty"): T with N = 20 + patching, M's reward maps over 16 rotations on the
// predicted image, and the exact lower-confidence-bound choice with sigma_a (eq. 6, 8).
//   pickahead_bench --benchmark_filter='BM_TransitionPrediction|BM_PredictionStep'

#include <benchmark/benchmark.h>

#include <filesystem>

#include "pickahead/agent/reward_uncertainty.hpp"
#include "pickahead/agent/transition_predictor.hpp"
#include "bench_scenes.hpp"

namespace pickahead {
namespace {

TransitionModelHandle bench_transition_model() {
  const std::string shipped = PICKAHEAD_MODELS_DIR "/transition-bicycle.pt";
  if (std::filesystem::exists(shipped)) return TransitionModelHandle::load(shipped);
  return TransitionModelHandle::create(TransitionModelConfig{}, 1);
}

struct PredictionScene {
  OrthographicImage image;
  Action action;
  TransitionModelHandle transition = bench_transition_model();
  ManipulationModelHandle manipulation = ManipulationModelHandle::load(PICKAHEAD_MODELS_DIR "/manipulation.pt");

  PredictionScene() {
    image = mixed_bin_image();
    image.image_to_world({0.0, 0.0}, action.pose.x, action.pose.y);
    action.pose.a = 0.3;
    action.primitive = Primitive::grasp_050;
  }
};

const PredictionScene& prediction_scene() {
  static const PredictionScene scene;
  return scene;
}

void BM_TransitionPrediction(benchmark::State& state) {
  const PredictionScene& scene = prediction_scene();
  TransitionPredictor predictor(scene.transition, static_cast<int>(state.range(0)), 1);
  for (auto _ : state) {
    Observation predicted = Observation::measured(scene.image, 0, BinGeometry{});
    benchmark::DoNotOptimize(predictor.apply(predicted, scene.action, 1.0));
  }
  state.SetLabel(to_string(scene.transition.config().architecture) + " width " +
                 std::to_string(scene.transition.config().generator_width));
}
BENCHMARK(BM_TransitionPrediction)->Arg(20)->Unit(benchmark::kMillisecond);

// The generator alone on a batch of N windows (the part of BM_TransitionPrediction in the network).
void BM_TransitionGenerator(benchmark::State& state) {
  const PredictionScene& scene = prediction_scene();
  const TransitionModelConfig& config = scene.transition.config();
  const auto n = static_cast<std::size_t>(state.range(0));
  TransitionBatch batch;
  batch.before.assign(n * transition_window_px * transition_window_px, -0.3f);
  batch.primitive.assign(n, 1);
  batch.reward.assign(n, 1.0f);
  if (config.uses_latent()) batch.z.assign(n * static_cast<std::size_t>(config.latent_size), 0.5f);
  for (auto _ : state) benchmark::DoNotOptimize(scene.transition.generate(batch));
}
BENCHMARK(BM_TransitionGenerator)->Arg(20)->Unit(benchmark::kMillisecond);

void BM_PredictionStep(benchmark::State& state) {
  const PredictionScene& scene = prediction_scene();
  TransitionPredictor predictor(scene.transition, 20, 1);
  const RewardMapConfig maps_config;  // 16 rotations
  for (auto _ : state) {
    Observation predicted = Observation::measured(scene.image, 0, BinGeometry{});
    predictor.apply(predicted, scene.action, 1.0);
    const RewardMaps maps = compute_reward_maps(scene.manipulation, predicted.image, maps_config);
    benchmark::DoNotOptimize(lower_confidence_bound_choice(maps, scene.manipulation, predicted.image,
                                                           predicted.variance_m2, maps_config, 1.0));
  }
}
BENCHMARK(BM_PredictionStep)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace pickahead
