// Costs of the simulated robot: depth images, grasps with placing, scene construction.
//   pickahead_bench [--benchmark_filter=...]

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "pickahead/robot/action_height.hpp"
#include "pickahead/robot/gripper.hpp"
#include "pickahead/sim/sim_robot.hpp"

namespace pickahead::sim {
namespace {

// Physics variants of BM_GraspAndPlace and BM_SceneReset: 0 = the defaults of PhysicsConfig,
// 1 = pyramidal cones with 10 solver iterations (cheaper per step).
SimConfig with_physics(SimConfig config, std::int64_t variant) {
  if (variant == 1) {
    config.physics.cone = "pyramidal";
    config.physics.solver_iterations = 10;
  }
  return config;
}

const char* physics_label(std::int64_t variant) {
  return variant == 1 ? "pyramidal, 10 iterations" : "default physics";
}

SimConfig blocks_config(int count, std::uint64_t seed, bool sensor_model = false) {
  SimConfig config;
  config.scene.object_set = "blocks";
  config.scene.object_count = count;
  config.seed = seed;
  config.camera.sensor_model = sensor_model;
  return config;
}

// render_depth of bin 0 holding 40 blocks; arg 1 adds the stereo sensor model (noise, edge dropouts).
void BM_DepthImage(benchmark::State& state) {
  const bool sensor_model = state.range(0) != 0;
  SimRobot robot(blocks_config(40, 1));
  for (auto _ : state) {
    OrthographicImage image = robot.render_depth(0, sensor_model);
    benchmark::DoNotOptimize(image.data().data());
  }
  const OrthographicImage image = robot.render_depth(0, false);
  state.counters["pixels"] = image.width() * image.height();
  state.SetLabel(sensor_model ? "sensor model" : "ground truth");
}
BENCHMARK(BM_DepthImage)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// take_image of bin 0 (settling, then rendering with the sensor model): what an agent pays per image.
void BM_TakeImage(benchmark::State& state) {
  SimRobot robot(blocks_config(40, 1, true));
  for (auto _ : state) {
    OrthographicImage image = robot.take_image(0);
    benchmark::DoNotOptimize(image.data().data());
  }
}
BENCHMARK(BM_TakeImage)->Unit(benchmark::kMillisecond);

// One grasp at the centre of a cube in bin 0 (from objects(), height from the ground-truth image by
// action_height), carried to bin 1 when held. Candidates: grasp_050 or grasp_025 at the cube's yaw or
// turned by pi/2, kept when the fingers clear the walls and reach at least 5 mm below the cube's top (in
// a dense layer the jaw patches see the neighbours, and the rule puts the fingers above them). The target
// is the highest cube among those tried least often in this scene. The scene is rebuilt when no candidate
// is left or after 60 grasps; choosing the target, rendering its image and rebuilding are untimed.
void BM_GraspAndPlace(benchmark::State& state) {
  std::uint64_t seed = 1;
  std::unique_ptr<SimRobot> robot;
  std::vector<int> tries;
  int grasps_in_scene = 0;
  long long grasps = 0, picked = 0, steps = 0, resets = 0, lost = 0, scenes = 0;
  const auto finish_scene = [&] {
    if (robot == nullptr) return;
    steps += robot->statistics().physics_steps;
    resets += robot->statistics().physics_resets;
    lost += robot->statistics().objects_lost;
  };
  for (auto _ : state) {
    state.PauseTiming();
    Action action;
    int target = -1;
    for (int attempt = 0; target < 0; ++attempt) {
      if (robot == nullptr || grasps_in_scene >= 60 || attempt > 0) {
        finish_scene();
        robot = std::make_unique<SimRobot>(with_physics(blocks_config(40, seed++), state.range(0)));
        tries.assign(40, 0);
        grasps_in_scene = 0;
        ++scenes;
      }
      const auto objects = robot->objects();
      const BinGeometry b = robot->bin(0);
      const OrthographicImage image = robot->render_depth(0, false);
      for (std::size_t i = 0; i < objects.size(); ++i) {
        const auto& o = objects[i];
        if (o.bin != 0) continue;
        const auto t = static_cast<std::size_t>(target);
        if (target >= 0 && (tries[i] > tries[t] || (tries[i] == tries[t] && o.z <= objects[t].z))) continue;
        bool found = false;
        for (const Primitive p : {Primitive::grasp_050, Primitive::grasp_025}) {
          for (const double turn : {0.0, 1.5707963267948966}) {
            Action candidate;
            candidate.primitive = p;
            candidate.pose = {o.x, o.y, 0.0, o.yaw + turn};
            candidate.pose.z = action_height(image, o.x, o.y, candidate.pose.a, p);
            if (found || fingers_hit_wall(candidate, b) || candidate.pose.z > o.z + 0.0125 - 0.005) continue;
            action = candidate;
            found = true;
          }
        }
        if (found) target = static_cast<int>(i);
      }
      if (target >= 0) ++tries[static_cast<std::size_t>(target)];
    }
  state.ResumeTiming();
    const Outcome outcome = robot->execute(action);
    benchmark::DoNotOptimize(outcome.reward);
    ++grasps;
    ++grasps_in_scene;
    picked += outcome.reward > 0;
  }
  finish_scene();
  const double n = static_cast<double>(std::max(1LL, grasps));
  state.counters["success"] = static_cast<double>(picked) / n;
  state.counters["steps_per_grasp"] = static_cast<double>(steps) / n;
  state.counters["physics_resets"] = static_cast<double>(resets);
  state.counters["objects_lost"] = static_cast<double>(lost);
  state.counters["scenes"] = static_cast<double>(scenes);
  state.SetLabel(physics_label(state.range(0)));
}
BENCHMARK(BM_GraspAndPlace)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MinTime(3.0);

// Building the world and letting 40 random blocks fall into bin 0 and settle (a new seed each time).
void BM_SceneReset(benchmark::State& state) {
  std::uint64_t seed = 100;
  for (auto _ : state) {
    SimRobot robot(with_physics(blocks_config(40, seed++), state.range(0)));
    benchmark::DoNotOptimize(robot.objects_in_bin(0));
  }
  state.SetLabel(physics_label(state.range(0)));
}
BENCHMARK(BM_SceneReset)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MinTime(3.0);

// place_objects with one cube: the reset the controlled-scene tests do per trial.
void BM_PlaceLoneCube(benchmark::State& state) {
  SimConfig config = blocks_config(0, 1);
  SimRobot robot(config);
  const BinGeometry b = robot.bin(0);
  std::mt19937_64 rng(1);
  for (auto _ : state) {
    robot.place_objects(0, {{make_object("block", rng), b.center_x_m, b.center_y_m, 0.3}});
  }
}
BENCHMARK(BM_PlaceLoneCube)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace pickahead::sim

BENCHMARK_MAIN();
