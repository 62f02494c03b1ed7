#pragma once
// LibTorch runtime set-up shared by everything that runs a network (LibTorch-free header).

#include <string>

namespace pickahead {

inline constexpr int default_torch_threads = 2;  // the development machine has 2 cores
// torch::set_num_threads (LibTorch starts with 1 thread here).
void configure_torch_threads(int threads = default_torch_threads);
int torch_threads();
// Called whenever a model is constructed: the first call sets the thread count unless
// configure_torch_threads was called before (default_torch_threads, or the environment variable
// PICKAHEAD_TORCH_THREADS when set), calls retain_freed_memory, and warns on stderr when OpenBLAS is not
// active.
//
// On a shared machine: LibTorch's OpenMP threads spin at every barrier, so when other processes keep the
// cores busy, 2 threads can be 10-20x slower than 1 (measured here: a tiny-network training step 466 ms
// with 2 threads vs 22 ms with 1). OMP_WAIT_POLICY=PASSIVE (read at start-up) removes most of the loss;
// PICKAHEAD_TORCH_THREADS=1 removes all of it.
void ensure_torch_runtime();
// glibc serves large blocks (every activation tensor of a map) with mmap and unmaps them on free, so each
// forward pass page-faults all its activations in again. In this VM a page fault costs ~20 us: the ten
// convolutions of a 16 x 144 x 144 map batch took 4.0 s instead of 0.6 s (a leaky ReLU over 10 M floats
// 200 ms instead of 8 ms). This makes malloc keep freed memory in the heap (no mmap, trimming only above
// retained_heap_trim_bytes), for the whole process; the heap then stays at its peak size.
void retain_freed_memory();
inline constexpr int retained_heap_trim_bytes = 1 << 30;  // 1 GiB

struct BlasInfo {
  std::string sgemm_library;  // resolved path of the library that provides sgemm_ ("" if none found)
  bool openblas = false;      // that library is OpenBLAS
  double matmul_512_ms = 0.0; // best of a few 512^3 float matmuls through LibTorch (0 unless measured)
};
// Which BLAS LibTorch's matrix products go to. Without OpenBLAS the reference BLAS is ~30x slower
// (see STACK.md). measure: also time the matmul.
BlasInfo blas_info(bool measure);
// True when OpenBLAS provides sgemm_ (check it at start-up: with the reference BLAS, transposed
// convolutions and matrix products are 10-30x slower).
bool openblas_active();

}  // namespace pickahead
