#include <gtest/gtest.h>
#include <dlfcn.h>
#include <link.h>

#include <climits>
#include <cstdio>
#include <algorithm>
#include <cstdlib>
#include <string>
#include <vector>

#include "pickahead/models/manipulation_model_handle.hpp"
#include "pickahead/models/torch_runtime.hpp"

namespace pickahead {
namespace {

std::string real_path(const char* path) {
  char buffer[PATH_MAX];
  return realpath(path, buffer) != nullptr ? std::string(buffer) : std::string(path);
}

// The resolved paths of every object loaded into this process (dl_iterate_phdr: what /proc/self/maps maps).
std::vector<std::string> loaded_objects() {
  std::vector<std::string> paths;
  dl_iterate_phdr(
      [](dl_phdr_info* info, std::size_t, void* out) {
        if (info->dlpi_name != nullptr && info->dlpi_name[0] != '\0') {
          static_cast<std::vector<std::string>*>(out)->push_back(real_path(info->dlpi_name));
        }
        return 0;
      },
      &paths);
  return paths;
}

bool library_needs(const std::string& library, const char* needed) {
  void* handle = dlopen(library.c_str(), RTLD_LAZY | RTLD_NOLOAD);
  if (handle == nullptr) return false;
  link_map* map = nullptr;
  bool found = false;
  if (dlinfo(handle, RTLD_DI_LINKMAP, &map) == 0 && map != nullptr) {
    const char* strings = nullptr;
    for (const ElfW(Dyn)* d = map->l_ld; d->d_tag != DT_NULL; ++d) {
      if (d->d_tag == DT_STRTAB) strings = reinterpret_cast<const char*>(d->d_un.d_ptr);
    }
    for (const ElfW(Dyn)* d = map->l_ld; strings != nullptr && d->d_tag != DT_NULL; ++d) {
      if (d->d_tag == DT_NEEDED && std::string(strings + d->d_un.d_val).find(needed) != std::string::npos) found = true;
    }
  }
  dlclose(handle);
  return found;
}

// Which BLAS LibTorch's sgemm_ calls bind to, not how fast it is (that is BM_Matmul in bench/): Debian's
// libtorch links libblas.so.3, which the alternatives point at OpenBLAS (a wrapper over
// libopenblas.so.0) or at the reference BLAS (.../blas/libblas.so.3, 15-30x slower). LibTorch's
// compile-time at::show_config() says "BLAS_INFO=open" either way, so only the loaded library tells.
TEST(TorchRuntime, OpenBlasIsActive) {
  ensure_torch_runtime();
  const BlasInfo info = blas_info(false);
  std::printf("[ blas ] sgemm_ from %s\n", info.sgemm_library.c_str());
  ASSERT_FALSE(info.sgemm_library.empty()) << "no library in this process provides sgemm_";
  EXPECT_TRUE(openblas_active()) << "LibTorch uses the BLAS in " << info.sgemm_library
                                 << ", not OpenBLAS: install libopenblas0-pthread or libopenblas0-openmp";
  EXPECT_EQ(info.matmul_512_ms, 0.0) << "not measured unless asked";
  // The same, found independently: the provider of sgemm_ is one of the loaded objects, not the
  // reference BLAS, and is OpenBLAS or a wrapper over it; OpenBLAS itself is loaded and says so.
  const std::vector<std::string> loaded = loaded_objects();
  EXPECT_NE(std::find(loaded.begin(), loaded.end(), info.sgemm_library), loaded.end()) << info.sgemm_library;
  EXPECT_EQ(info.sgemm_library.find("/blas/libblas.so"), std::string::npos) << "the reference BLAS";
  using GetConfig = const char* (*)();
  const auto get_config = reinterpret_cast<GetConfig>(dlsym(RTLD_DEFAULT, "openblas_get_config"));
  ASSERT_NE(get_config, nullptr) << "OpenBLAS is not loaded";
  EXPECT_EQ(std::string(get_config()).rfind("OpenBLAS", 0), 0u) << get_config();
  Dl_info config_where{};
  ASSERT_NE(dladdr(reinterpret_cast<void*>(get_config), &config_where), 0);
  const std::string openblas = real_path(config_where.dli_fname);
  EXPECT_TRUE(info.sgemm_library == openblas || library_needs(info.sgemm_library, "libopenblas"))
      << info.sgemm_library << " is neither " << openblas << " nor a wrapper over it";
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
