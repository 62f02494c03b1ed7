#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>

#include "pickahead/models/manipulation_model_handle.hpp"
#include "pickahead/models/torch_runtime.hpp"

namespace pickahead {
namespace {

// The reference BLAS takes ~45 ms for a 512^3 matmul on this machine, OpenBLAS 1-3 ms with 2 threads.
constexpr double max_matmul_512_ms = 20.0;

TEST(TorchRuntime, OpenBlasIsActive) {
  const BlasInfo info = blas_info(true);
  std::printf("[ blas ] sgemm_ from %s, 512^3 matmul %.2f ms\n", info.sgemm_library.c_str(), info.matmul_512_ms);
  EXPECT_TRUE(openblas_active()) << "LibTorch uses the BLAS in " << info.sgemm_library
                                 << ", not OpenBLAS: install libopenblas0-pthread or libopenblas0-openmp";
  EXPECT_FALSE(info.sgemm_library.empty());
  EXPECT_LT(info.matmul_512_ms, max_matmul_512_ms) << "a 512^3 matmul is as slow as with the reference BLAS";
}

TEST(TorchRuntime, CreatingAModelConfiguresTwoThreads) {
  const auto handle = ManipulationModelHandle::create(ManipulationModelConfig::tiny(), 1);
  EXPECT_FALSE(handle.empty());
  const char* override_threads = std::getenv("PICKAHEAD_TORCH_THREADS");
  EXPECT_EQ(torch_threads(), override_threads != nullptr ? std::atoi(override_threads) : default_torch_threads);
  EXPECT_THROW(handle.predict_windows(std::vector<float>(100)), std::invalid_argument);
  EXPECT_THROW(ManipulationModelHandle().config(), std::logic_error);
}

}  // namespace
}  // namespace pickahead
