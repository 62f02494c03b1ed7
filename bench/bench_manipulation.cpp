// Costs of the manipulation model M (models/manipulation_model.hpp) itself, freshly initialised (the
// cost does not depend on the weights), eval mode, with the default or the tiny widths (arg 0: 1 = tiny).
// BM_ManipulationForward: forward() on a batch of inputs, args {tiny, batch, side px}: {., 1, 32} one
//   window, {., 64, 32} a training batch of windows, {., 16, 144} 16 canvases of a reward map.
// BM_ManipulationInfer: infer() (BatchNorm folded into the convolutions) on the same 16 canvases.
// BM_ManipulationTrainStep: one Adam step of manipulation_loss on 64 windows (training mode).
//   pickahead_bench --benchmark_filter=BM_Manipulation

#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <cstdint>

#include "pickahead/models/manipulation_model.hpp"
#include "pickahead/models/torch_runtime.hpp"

namespace pickahead {
namespace {

ManipulationModel bench_manipulation_model(bool tiny) {
  torch::manual_seed(7);
  ManipulationModel model(tiny ? ManipulationModelConfig::tiny() : ManipulationModelConfig{});
  model->eval();
  return model;
}

void label_and_count(benchmark::State& state, const ManipulationModel& model, bool tiny) {
  std::int64_t parameters = 0;
  for (const auto& p : model->parameters()) parameters += p.numel();
  state.counters["parameters"] = static_cast<double>(parameters);
  state.counters["threads"] = torch_threads();
  state.SetLabel(tiny ? "tiny widths" : "default widths");
}

void BM_ManipulationForward(benchmark::State& state) {
  const bool tiny = state.range(0) != 0;
  ManipulationModel model = bench_manipulation_model(tiny);
  const torch::NoGradGuard no_grad;
  const torch::Tensor input = torch::rand({state.range(1), 1, state.range(2), state.range(2)});
  for (auto _ : state) benchmark::DoNotOptimize(model->forward(input).reward_logits.data_ptr<float>());
  label_and_count(state, model, tiny);
}
BENCHMARK(BM_ManipulationForward)
    ->ArgsProduct({{0, 1}, {1}, {32}})
    ->ArgsProduct({{0, 1}, {64}, {32}})
    ->ArgsProduct({{0, 1}, {16}, {144}})
    ->Unit(benchmark::kMillisecond);

void BM_ManipulationInfer(benchmark::State& state) {
  const bool tiny = state.range(0) != 0;
  ManipulationModel model = bench_manipulation_model(tiny);
  const torch::Tensor canvases = torch::rand({16, 1, 144, 144});
  for (auto _ : state) benchmark::DoNotOptimize(model->infer(canvases).reward_logits.data_ptr<float>());
  label_and_count(state, model, tiny);
}
BENCHMARK(BM_ManipulationInfer)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_ManipulationTrainStep(benchmark::State& state) {
  const bool tiny = state.range(0) != 0;
  ManipulationModel model = bench_manipulation_model(tiny);
  model->train();
  torch::optim::Adam optimizer(model->parameters(), torch::optim::AdamOptions(1e-3));
  constexpr std::int64_t batch = 64;
  const torch::Tensor windows = torch::rand({batch, 1, 32, 32});
  const torch::Tensor primitive = torch::zeros({batch}, torch::kLong);
  const torch::Tensor reward = torch::ones({batch});
  const torch::Tensor type = torch::ones({batch}, torch::kLong);
  for (auto _ : state) {
    optimizer.zero_grad();
    manipulation_loss(model->forward(windows), primitive, reward, type).total.backward();
    optimizer.step();
  }
  label_and_count(state, model, tiny);
}
BENCHMARK(BM_ManipulationTrainStep)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace pickahead
