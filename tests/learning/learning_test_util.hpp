#pragma once
// Helpers shared by the learning tests.

#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "pickahead/learning/training_set.hpp"

namespace pickahead {

// An empty temporary folder of this process, e.g. /tmp/pickahead_learning_kill_1234.
inline std::filesystem::path fresh_test_dir(const std::string& name) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("pickahead_learning_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// Windows with a bright 10 px square in the centre are successful grasps, empty windows are not. Every
// `shift_every`-th sample (from the first; 0: none) is a shift_x instead of a grasp_050; sample i belongs to
// episode i % episodes.
inline TrainingSet synthetic_set(int n, std::uint64_t seed, int shift_every = 0, int episodes = 8) {
  TrainingSet set;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> noise(0.0f, 0.05f);
  for (int i = 0; i < n; ++i) {
    const bool object = i % 2 == 0;
    std::vector<float> window(32 * 32);
    for (int v = 0; v < 32; ++v) {
      for (int u = 0; u < 32; ++u) {
        const bool inside = object && std::abs(u - 16) < 5 && std::abs(v - 16) < 5;
        window[static_cast<std::size_t>(v * 32 + u)] = (inside ? 0.6f : 0.2f) + noise(rng);
      }
    }
    const bool shift = shift_every > 0 && i % shift_every == 0;
    set.append(window, shift ? Primitive::shift_x : Primitive::grasp_050, object ? 1.0 : 0.0, object ? 1 : 0,
               i % episodes);
  }
  return set;
}

}  // namespace pickahead
