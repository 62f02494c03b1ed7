// Cost of one prediction of the transition model (prediction/transition_predictor.hpp): N latent samples of a
// 64 x 64 window in one batched pass, sigma_s^2 (eq. 5), and patching the window and the variance into
// the bin image (eq. 2, 7). With models/transition-bicycle.pt when it exists (else the default
// architecture, freshly initialised: the same cost). Arg: N.
// BM_TransitionGenerator: the generator alone on a batch of N (nearly all of the above).
// BM_PredictionStep: one whole step of the predict-instead-of-measure loop (docs/transition.md,
// "Prediction with uncertainty"): T with N = 20 + patching, M's reward maps over 16 rotations on the
// predicted image, and the lower-confidence-bound choice with the exact sigma_a (eq. 6, 8). Arg:
//   0: maps over the whole image, recomputed from scratch, and lower_confidence_bound_choice over all
//      cells (the step as it was before the policy computed only what it needs);
//   1: the learned policy's decide() (`single`, defaults): maps of the cells in the bin only, updated
//      from the maps of the measured image before (RewardMapCache) where T changed the image;
//   2: as 1, with T's change kept only within change_radius_m of the action (about the one object a
//      grasp removes: what a change mask in T would give; today's T rewrites and blurs its whole window).
// Each iteration starts from the measured image, on which the policy decides untimed (t = 0), as the loop does.
// Counters: the parts of a step (ms) and the cells recomputed per step.
//   pickahead_bench --benchmark_filter='BM_TransitionPrediction|BM_PredictionStep'

#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <filesystem>

#include "pickahead/agent/learned_policy.hpp"
#include "pickahead/rewards/reward_uncertainty.hpp"
#include "pickahead/prediction/transition_predictor.hpp"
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
  BinGeometry bin;
  Action action;
  TransitionModelHandle transition = bench_transition_model();
  ManipulationModelHandle manipulation = ManipulationModelHandle::load(PICKAHEAD_MODELS_DIR "/manipulation.pt");

  PredictionScene() {
    BinScene scene = mixed_bin_scene();
    image = std::move(scene.image);
    bin = scene.bin;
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
BENCHMARK(BM_TransitionGenerator)->Arg(20)->Arg(80)->Arg(320)->Unit(benchmark::kMillisecond);

// Mode 2 of BM_PredictionStep: the radius of the changed region around the action (a 2.5 cm cube's
// half diagonal is 18 mm).
constexpr double change_radius_m = 0.02;

double since_ms(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

void BM_PredictionStep(benchmark::State& state) {
  const PredictionScene& scene = prediction_scene();
  const int mode = static_cast<int>(state.range(0));
  TransitionPredictor predictor(scene.transition, 20, 1);
  const RewardMapConfig maps_config;  // 16 rotations
  LearnedPolicy policy(scene.manipulation);
  std::mt19937_64 rng(1);
  const Observation measured = Observation::measured(scene.image, 0, scene.bin);
  double transition_ms = 0.0, decide_ms = 0.0, maps_ms = 0.0, recomputed = 0.0;
  for (auto _ : state) {
    if (mode != 0) {
      state.PauseTiming();
      benchmark::DoNotOptimize(policy.decide(measured, rng));
      state.ResumeTiming();
    }
    const auto start = std::chrono::steady_clock::now();
    Observation predicted = measured;
    predictor.apply(predicted, scene.action, 1.0);
    if (mode == 2) {
      OrthographicImage& image = predicted.image;
      const ImagePoint centre = image.world_to_image(scene.action.pose.x, scene.action.pose.y);
      for (int v = 0; v < image.height(); ++v) {
        for (int u = 0; u < image.width(); ++u) {
          const ImagePoint p = image.point_of_pixel(u, v);
          if (std::hypot(p.x - centre.x, p.y - centre.y) > change_radius_m) image.at(u, v) = measured.image.at(u, v);
        }
      }
    }
    transition_ms += since_ms(start);
    const auto decide_start = std::chrono::steady_clock::now();
    if (mode == 0) {
      const RewardMaps maps = compute_reward_maps(scene.manipulation, predicted.image, maps_config);
      maps_ms += maps.timing.total_ms;
      recomputed += static_cast<double>(cell_count(maps.computed));
      benchmark::DoNotOptimize(lower_confidence_bound_choice(maps, scene.manipulation, predicted.image,
                                                             predicted.variance_m2, maps_config, 1.0));
    } else {
      benchmark::DoNotOptimize(policy.decide(predicted, rng));
      maps_ms += policy.last_maps().timing.total_ms;
      recomputed += static_cast<double>(policy.last_map_update().recomputed);
    }
    decide_ms += since_ms(decide_start);
  }
  const auto n = static_cast<double>(state.iterations());
  state.counters["transition_ms"] = transition_ms / n;
  state.counters["maps_ms"] = maps_ms / n;
  state.counters["decide_ms"] = decide_ms / n;
  state.counters["cells"] = recomputed / n;
  state.SetLabel(mode == 0 ? "whole maps, all cells" : mode == 1 ? "policy, as T patches" : "policy, change within 20 mm");
}
BENCHMARK(BM_PredictionStep)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

// The policy's choice alone (choose_from_maps, `single`, defaults) on the maps of the cells in the bin of
// one predicted state (T's patch at the action): arg 0 without sigma_a (as on a measured image), 1 with
// the lower confidence bound and the exact sigma_a of the candidates (reward_variance_exact).
void BM_PolicyChoice(benchmark::State& state) {
  const PredictionScene& scene = prediction_scene();
  const bool with_sigma = state.range(0) != 0;
  TransitionPredictor predictor(scene.transition, 20, 1);
  Observation predicted = Observation::measured(scene.image, 0, scene.bin);
  predictor.apply(predicted, scene.action, 1.0);
  const LearnedPolicyConfig config;
  const RewardMapGeometry geometry = reward_map_geometry(predicted.image, scene.manipulation.config(), config.maps);
  const RewardMaps maps = compute_reward_maps(scene.manipulation, predicted.image, config.maps,
                                              cells_in_bin(geometry, predicted.image, scene.bin));
  int variance_calls = 0;
  std::size_t variance_cells = 0;
  const ActionUncertainty uncertainty{config.lcb_alpha, config.lcb_initial_candidates,
                                      [&](const std::vector<MapIndex>& cells) {
                                        ++variance_calls;
                                        variance_cells += cells.size();
                                        return reward_variance_exact(scene.manipulation, maps.geometry,
                                                                     predicted.image, predicted.variance_m2,
                                                                     config.maps, cells);
                                      }};
  std::mt19937_64 rng(1);
  for (auto _ : state) {
    benchmark::DoNotOptimize(choose_from_maps(maps, predicted.image, scene.bin, 0, config, rng, {},
                                              with_sigma ? &uncertainty : nullptr));
  }
  const auto n = static_cast<double>(state.iterations());
  state.counters["variance_calls"] = variance_calls / n;
  state.counters["variance_cells"] = static_cast<double>(variance_cells) / n;
  state.SetLabel(with_sigma ? "with sigma_a" : "without sigma_a");
}
BENCHMARK(BM_PolicyChoice)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace pickahead
