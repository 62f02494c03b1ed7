#include "pickahead/models/torch_runtime.hpp"

#include <dlfcn.h>
#include <malloc.h>
#include <torch/torch.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <climits>
#include <cstdlib>
#include <iostream>
#include <mutex>

namespace pickahead {

namespace {

std::atomic<bool> threads_configured{false};
constexpr int max_torch_threads = 256;  // sanity bound for PICKAHEAD_TORCH_THREADS

// Size and repetitions of the matmul that blas_info times (best of the repetitions).
constexpr int64_t matmul_size = 512;
constexpr int matmul_repetitions = 5;

std::string resolved_path(const char* path) {
  if (path == nullptr) return {};
  char buffer[PATH_MAX];
  if (realpath(path, buffer) == nullptr) return path;
  return buffer;
}

}  // namespace

void configure_torch_threads(int threads) {
  torch::set_num_threads(std::max(1, threads));
  threads_configured = true;
}

int torch_threads() { return torch::get_num_threads(); }

void ensure_torch_runtime() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (!threads_configured) {
      int threads = default_torch_threads;
      if (const char* text = std::getenv("PICKAHEAD_TORCH_THREADS")) {
        const int parsed = std::atoi(text);
        if (parsed >= 1 && parsed <= max_torch_threads) {
          threads = parsed;
        } else {
          std::cerr << "pickahead: warning: ignoring PICKAHEAD_TORCH_THREADS=" << text << " (expected 1.."
                    << max_torch_threads << ")\n";
        }
      }
      configure_torch_threads(threads);
    }
    retain_freed_memory();
    if (!openblas_active()) {
      const BlasInfo info = blas_info(false);
      std::cerr << "pickahead: warning: LibTorch's BLAS is not OpenBLAS (sgemm_ from "
                << (info.sgemm_library.empty() ? std::string("nowhere") : info.sgemm_library)
                << "); matrix products and transposed convolutions will be 10-30x slower. Install "
                   "libopenblas0-pthread or libopenblas0-openmp.\n";
    }
  });
}

void retain_freed_memory() {
  mallopt(M_MMAP_MAX, 0);  // large blocks from the heap as well
  mallopt(M_TRIM_THRESHOLD, retained_heap_trim_bytes);
}

BlasInfo blas_info(bool measure) {
  BlasInfo info;
  // LibTorch calls the Fortran BLAS symbol sgemm_; the dynamic linker binds it to the first library in
  // the global scope that defines it, which is what RTLD_DEFAULT finds as well.
  void* sgemm = dlsym(RTLD_DEFAULT, "sgemm_");
  Dl_info where{};
  if (sgemm != nullptr && dladdr(sgemm, &where) != 0 && where.dli_fname != nullptr) {
    info.sgemm_library = resolved_path(where.dli_fname);
    // The Debian alternatives put OpenBLAS' libblas.so.3 under .../openblas-<variant>/; a library of
    // another name still counts when it exports OpenBLAS' own API.
    bool exports_openblas_api = false;
    if (void* handle = dlopen(where.dli_fname, RTLD_LAZY | RTLD_NOLOAD)) {
      exports_openblas_api = dlsym(handle, "openblas_get_config") != nullptr;
      dlclose(handle);
    }
    info.openblas = info.sgemm_library.find("openblas") != std::string::npos || exports_openblas_api;
  }
  if (measure) {
    torch::NoGradGuard no_grad;
    const torch::Tensor a = torch::rand({matmul_size, matmul_size});
    const torch::Tensor b = torch::rand({matmul_size, matmul_size});
    torch::Tensor c = torch::mm(a, b);  // warm-up
    double best_ms = 1e30;
    for (int i = 0; i < matmul_repetitions; ++i) {
      const auto start = std::chrono::steady_clock::now();
      c = torch::mm(a, b);
      const auto stop = std::chrono::steady_clock::now();
      best_ms = std::min(best_ms, std::chrono::duration<double, std::milli>(stop - start).count());
    }
    info.matmul_512_ms = best_ms;
  }
  return info;
}

bool openblas_active() { return blas_info(false).openblas; }

}  // namespace pickahead
