#pragma once
// Scenes shared by the benchmarks.

#include "pickahead/sim/sim_robot.hpp"

namespace pickahead {

// Bin 0 with 25 `mixed` objects (seed 1): a typical, full bin. Its ideal depth image and its geometry.
struct BinScene {
  OrthographicImage image;
  BinGeometry bin;
};

inline BinScene mixed_bin_scene() {
  sim::SimConfig config;
  config.scene.object_set = "mixed";
  config.scene.object_count = 25;
  config.seed = 1;
  sim::SimRobot robot(config);
  return {robot.render_depth(0, false), robot.bin(0)};
}

inline OrthographicImage mixed_bin_image() { return mixed_bin_scene().image; }

}  // namespace pickahead
