// Cost of the reward uncertainty sigma_a (rewards/reward_uncertainty.hpp) on a simulated bin image with
// the shipped model models/manipulation.pt, 16 rotations over the whole image, and a variance patch of one
// transition-model window (64 x 64 px at 500 px/m = 0.128 m, sigma 5 mm, turned by 0.3 rad) at the image
// centre. Arg 0: the exact LCB choice (eq. 8); 1: the estimator (S = 8) for all cells; 2: the shortcut.
// Counters of arg 1: median and 90th percentile relative error of sigma_a^2 against the exact value over
// 1000 random cells with non-zero exact sigma_a.
//   pickahead_bench --benchmark_filter=BM_RewardUncertainty

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "pickahead/rewards/reward_uncertainty.hpp"
#include "bench_scenes.hpp"

namespace pickahead {
namespace {

struct UncertaintyScene {
  OrthographicImage image;
  BinGeometry bin;
  std::vector<float> variance;
  ManipulationModelHandle model = ManipulationModelHandle::load(PICKAHEAD_MODELS_DIR "/manipulation.pt");
  RewardMapConfig maps_config;  // 16 rotations, whole image
  RewardMaps maps;

  UncertaintyScene() {
    BinScene scene = mixed_bin_scene();
    image = std::move(scene.image);
    bin = scene.bin;
    variance.assign(image.data().size(), 0.0f);
    constexpr int window_px = 64;
    constexpr double window_side_m = 0.128;
    constexpr float sigma_m = 0.005f;
    const std::vector<float> window(window_px * window_px, sigma_m * sigma_m);
    patch_window(image, variance, WindowPose{{0.0, 0.0}, 0.3}, window_side_m, window_px, window, PatchMode::add);
    maps = compute_reward_maps(model, image, maps_config);
  }
};

const UncertaintyScene& uncertainty_scene() {
  static const UncertaintyScene scene;
  return scene;
}

void estimator_error(benchmark::State& state, const UncertaintyScene& scene, const RewardVarianceMaps& estimate) {
  const auto& g = estimate.geometry;
  std::vector<MapIndex> active;
  for (int r = 0; r < g.rotations(); ++r) {
    for (int p = 0; p < primitive_count; ++p) {
      for (int v = 0; v < g.rows; ++v) {
        for (int u = 0; u < g.cols; ++u) {
          const MapIndex cell{r, primitive_from_index(p), v, u};
          if (estimate.at(cell) > 0.0f) active.push_back(cell);
        }
      }
    }
  }
  std::mt19937_64 rng(3);
  std::shuffle(active.begin(), active.end(), rng);
  active.resize(std::min<std::size_t>(active.size(), 1000));
  const auto exact = reward_variance_exact(scene.model, scene.image, scene.variance, scene.maps_config, active);
  std::vector<double> errors;
  double largest = 0.0;
  for (std::size_t i = 0; i < active.size(); ++i) {
    if (exact[i] <= 0.0f) continue;
    errors.push_back(std::abs(estimate.at(active[i]) - exact[i]) / exact[i]);
    largest = std::max(largest, std::sqrt(double{exact[i]}));
  }
  std::sort(errors.begin(), errors.end());
  if (errors.empty()) return;
  state.counters["median_rel_err"] = errors[errors.size() / 2];
  state.counters["p90_rel_err"] = errors[errors.size() * 9 / 10];
  state.counters["max_sigma"] = largest;
}

void BM_RewardUncertainty(benchmark::State& state) {
  const UncertaintyScene& scene = uncertainty_scene();
  const auto method = state.range(0);
  RewardUncertaintyConfig config;
  RewardVarianceMaps last;
  for (auto _ : state) {
    if (method == 0) {
      const auto choice = lower_confidence_bound_choice(scene.maps, scene.model, scene.image, scene.variance,
                                                        scene.maps_config, 1.0, config);
      state.counters["evaluated"] = choice.evaluated;
      state.counters["gradients"] = choice.gradients;
      state.counters["sigma"] = choice.sigma;
    } else if (method == 1) {
      last = reward_variance_estimate(scene.model, scene.image, scene.variance, scene.maps_config, config);
    } else {
      last = reward_variance_shortcut(scene.model, scene.image, scene.variance, scene.maps_config);
    }
  }
  if (method != 0) {
    state.counters["active_cells"] = static_cast<double>(last.active_cells);
    state.counters["resample_ms"] = last.timing.resample_ms;
    state.counters["network_ms"] = last.timing.network_ms;
    estimator_error(state, scene, last);
  }
  state.counters["map_cells"] = static_cast<double>(scene.maps.rewards.size());
  state.SetLabel(method == 0 ? "LCB choice, exact" : method == 1 ? "estimator, S = 8" : "shortcut (baseline)");
}
BENCHMARK(BM_RewardUncertainty)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

// The reward maps themselves (rewards/reward_maps.hpp) over the same image, 16 rotations. Arg 0: side of
// the covered region in mm (0 = every cell inside the image: the lower bound of any sigma_a for all
// cells, which needs at least this one pass of M; 244 = the original's region); arg 1: 0 = the shipped M,
// 1 = a freshly initialised M of the tiny widths of the tests; arg 2: 1 = only the cells whose centre is
// in the bin (cells_in_bin, what the policy computes).
void BM_RewardMaps(benchmark::State& state) {
  const UncertaintyScene& scene = uncertainty_scene();
  const bool tiny = state.range(1) != 0;
  const bool in_bin = state.range(2) != 0;
  const ManipulationModelHandle model =
      tiny ? ManipulationModelHandle::create(ManipulationModelConfig::tiny(), 1) : scene.model;
  RewardMapConfig config = scene.maps_config;
  config.region_side_m = static_cast<double>(state.range(0)) / 1000.0;
  const RewardMapGeometry geometry = reward_map_geometry(scene.image, model.config(), config);
  const CellBlocks cells = in_bin ? cells_in_bin(geometry, scene.image, scene.bin) : all_cell_blocks(geometry);
  RewardMaps maps;
  for (auto _ : state) maps = compute_reward_maps(model, scene.image, config, cells);
  state.counters["cells_per_rotation"] = static_cast<double>(cell_count(cells)) / geometry.rotations();
  state.counters["canvas_px"] = maps.geometry.canvas_px;
  state.counters["forward_ms"] = maps.timing.forward_ms;
  state.counters["resample_ms"] = maps.timing.resample_ms;
  state.counters["output_ms"] = maps.timing.output_ms;
  state.SetLabel(std::string(tiny ? "tiny M" : "shipped M") +
                 (state.range(0) == 0 ? ", whole image" : ", " + std::to_string(state.range(0)) + " mm region") +
                 (in_bin ? ", cells in the bin" : ""));
}
BENCHMARK(BM_RewardMaps)
    ->Args({0, 0, 0})
    ->Args({244, 0, 0})
    ->Args({150, 0, 0})
    ->Args({0, 1, 0})
    ->Args({0, 0, 1})
    ->Unit(benchmark::kMillisecond);

// RewardMapCache (rewards/reward_maps.hpp) after a change of the image, on the cells in the bin: the maps
// of the image are cached, then the changed image is computed (timed), alternately. Arg: side of the
// changed square in mm at the image centre, turned by 0.3 rad (128 = a whole window of T; 40 = about one
// object removed).
void BM_RewardMapUpdate(benchmark::State& state) {
  const UncertaintyScene& scene = uncertainty_scene();
  const double side_m = static_cast<double>(state.range(0)) / 1000.0;
  OrthographicImage changed = scene.image;
  constexpr int patch_px = 32;
  const std::vector<float> raised(patch_px * patch_px, static_cast<float>(scene.image.camera().z - 0.01));
  patch_window(changed, changed.data(), WindowPose{{0.0, 0.0}, 0.3}, side_m, patch_px, raised, PatchMode::replace);
  const RewardMapGeometry geometry = reward_map_geometry(scene.image, scene.model.config(), scene.maps_config);
  const CellBlocks region = cells_in_bin(geometry, scene.image, scene.bin);
  RewardMapCache cache;
  double recomputed = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    cache.compute(scene.model, scene.image, scene.maps_config, region);
    state.ResumeTiming();
    cache.compute(scene.model, changed, scene.maps_config, region);
    recomputed += static_cast<double>(cache.last_update().recomputed);
  }
  state.counters["cells"] = recomputed / static_cast<double>(state.iterations());
  state.counters["region_cells"] = static_cast<double>(cell_count(region));
  state.SetLabel(std::to_string(state.range(0)) + " mm changed");
}
BENCHMARK(BM_RewardMapUpdate)->Arg(128)->Arg(40)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace pickahead
