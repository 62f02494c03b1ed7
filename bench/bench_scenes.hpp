#pragma once
// Scenes shared by the benchmarks.

#include "pickahead/sim/sim_robot.hpp"

namespace pickahead {

// The ideal depth image of bin 0 with 25 `mixed` objects (seed 1): a typical, full bin.
inline OrthographicImage mixed_bin_image() {
  sim::SimConfig config;
  config.scene.object_set = "mixed";
  config.scene.object_count = 25;
  config.seed = 1;
  sim::SimRobot robot(config);
  return robot.render_depth(0, false);
}

}  // namespace pickahead
