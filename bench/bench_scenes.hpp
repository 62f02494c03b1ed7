#pragma once
// Scenes shared by the benchmarks.

#include <cstdint>

#include "pickahead/sim/sim_robot.hpp"

namespace pickahead {

// Bin 0 with 25 `mixed` objects (seed 1): a typical, full bin. Its ideal depth image and its geometry.
struct BinScene {
  OrthographicImage image;
  BinGeometry bin;
};

// Bin 0 of a fresh scene of `count` objects of `set`: its ideal depth image and its geometry.
inline BinScene bin_scene(const char* set, int count, std::uint64_t seed) {
  sim::SimConfig config;
  config.scene.object_set = set;
  config.scene.object_count = count;
  config.seed = seed;
  sim::SimRobot robot(config);
  return {robot.render_depth(0, false), robot.bin(0)};
}

inline BinScene mixed_bin_scene() { return bin_scene("mixed", 25, 1); }

inline OrthographicImage mixed_bin_image() { return mixed_bin_scene().image; }

}  // namespace pickahead
