// Costs of the image operations the policies run per window.
//   pickahead_bench --benchmark_filter=BM_CropWindow

#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "pickahead/image/orthographic_image.hpp"

namespace pickahead {
namespace {

// One 64-pixel crop_window from a 200 x 300 image at 2000 px/m (a yaw of 0.7 rad, the centre moving by
// 0.1 mm a crop). Arg: window side in mm; 32 samples the image at its native density (k = 1), 100
// downsamples (k = 4).
void BM_CropWindow(benchmark::State& state) {
  std::mt19937 gen(42);
  std::uniform_real_distribution<float> depth(0.25f, 0.35f);
  OrthographicImage image(200, 300, 2000, 0.2, 0.5);
  for (float& d : image.data()) d = depth(gen);
  const double side_m = 0.001 * static_cast<double>(state.range(0));
  int r = 0;
  for (auto _ : state) {
    const std::vector<float> window = crop_window(image, {{0.0001 * (r++ % 50), 0.0}, 0.7}, side_m, 64);
    benchmark::DoNotOptimize(window.data());
  }
  state.SetLabel(side_m * 2000 / 64 <= 1.0 ? "native density" : "downsampled");
}
BENCHMARK(BM_CropWindow)->Arg(32)->Arg(100)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace pickahead
