// LibTorch's BLAS: a float matmul through torch::mm, with the BLAS that ensure_torch_runtime found.
// OpenBLAS takes 1-3 ms for 512^3 on 2 threads here, the reference BLAS ~45 ms (tests/models checks
// which library it is, this how fast).
//   pickahead_bench --benchmark_filter=BM_Matmul

#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include "pickahead/models/torch_runtime.hpp"

namespace pickahead {
namespace {

// Arg: the side n of the n x n by n x n product.
void BM_Matmul(benchmark::State& state) {
  ensure_torch_runtime();
  const torch::NoGradGuard no_grad;
  const torch::Tensor a = torch::rand({state.range(0), state.range(0)});
  const torch::Tensor b = torch::rand({state.range(0), state.range(0)});
  for (auto _ : state) benchmark::DoNotOptimize(torch::mm(a, b).data_ptr<float>());
  const BlasInfo info = blas_info(false);
  state.counters["threads"] = torch_threads();
  state.SetLabel(info.openblas ? "OpenBLAS" : "not OpenBLAS: " + info.sgemm_library);
}
BENCHMARK(BM_Matmul)->Arg(512)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace pickahead
