// pickahead: the command-line interface. Every experiment command can print its result as one JSON
// object on the last line of stdout (--json).

#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "pickahead/core/config.hpp"
#include "pickahead/experiments/box_and_blocks.hpp"
#include "pickahead/image/png_io.hpp"
#include "pickahead/sim/sim_robot.hpp"

namespace {

using namespace pickahead;

// Options shared by the commands that build a simulated scene.
struct SceneOptions {
  std::string objects = "blocks";
  int count = 40;
  std::uint64_t seed = 0;
  std::string config_file;
  bool no_sensor_model = false;

  void add_to(CLI::App& app, const char* default_objects, int default_count) {
    objects = default_objects;
    count = default_count;
    app.add_option("--objects", objects, "object set")
        ->check(CLI::IsMember({"blocks", "mixed", "novel"}))
        ->capture_default_str();
    app.add_option("--count", count, "objects dropped into bin 0")->check(CLI::Range(0, 500))->capture_default_str();
    app.add_option("--seed", seed, "random seed: the same seed gives bit-identical results")->capture_default_str();
    app.add_option("--config", config_file, "JSON file with simulation settings (see docs/config.md)")
        ->check(CLI::ExistingFile);
  }

  sim::SimConfig sim_config(bool sensor_model) const {
    sim::SimConfig config = config_file.empty() ? sim::SimConfig{} : sim::SimConfig::from_json(read_json_file(config_file));
    config.scene.object_set = objects;
    config.scene.object_count = count;
    config.seed = seed;
    config.camera.sensor_model = sensor_model;
    return config;
  }
};

int render(const SceneOptions& scene, const std::string& out, const std::string& color, bool sensor_model) {
  sim::SimRobot robot(scene.sim_config(sensor_model));
  const OrthographicImage image = robot.render_depth(0, sensor_model);
  write_depth_png(out, image);
  std::printf("wrote %s: %d x %d pixels, %.0f px/m, depth %.3f-%.3f m, %d objects in bin 0\n", out.c_str(),
              image.width(), image.height(), image.pixel_density(), image.depth_min_m(), image.depth_max_m(),
              robot.objects_in_bin(0));
  if (!color.empty()) {
    write_rgb_png(color, robot.take_color_image(0));
    std::printf("wrote %s\n", color.c_str());
  }
  return 0;
}

int run(const SceneOptions& scene, const std::string& policy_name, double duration_s, int repeat, bool json) {
  std::vector<EpisodeResult> episodes;
  for (int r = 0; r < repeat; ++r) {
    SceneOptions options = scene;
    options.seed = scene.seed + static_cast<std::uint64_t>(r);
    // Experiments run with the camera's sensor model on (noise, missing pixels at edges).
    sim::SimRobot robot(options.sim_config(!scene.no_sensor_model));
    auto policy = make_baseline_policy(policy_name);
    std::mt19937_64 rng(options.seed ^ 0x9e3779b97f4a7c15ULL);
    EpisodeLimits limits;
    limits.duration_s = duration_s;
    EpisodeResult result = run_episode(robot, *policy, limits, rng);
    result.objects = options.objects;
    result.count = options.count;
    result.seed = options.seed;
    episodes.push_back(result);
    if (repeat > 1) {
      std::fprintf(stderr, "\r[%d/%d] seed %llu: %d picks, %.1f%% grasp rate", r + 1, repeat,
                   static_cast<unsigned long long>(options.seed), result.picks, 100 * result.grasp_rate());
      if (r + 1 == repeat) std::fprintf(stderr, "\n");
    }
  }
  std::cout << summary_table(episodes);
  if (json) std::cout << summary_json(episodes).dump() << std::endl;
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"pickahead: uncertainty-aware robotic bin picking in simulation"};
  app.require_subcommand(1);

  SceneOptions render_scene;
  std::string render_out, render_color;
  bool render_sensor = false;
  auto* render_cmd = app.add_subcommand("render", "write the 16-bit depth image of bin 0 of a freshly dropped scene");
  render_scene.add_to(*render_cmd, "blocks", 40);
  render_cmd->add_option("--out", render_out, "16-bit depth PNG to write")->required();
  render_cmd->add_option("--color", render_color, "also write a colour picture (8-bit RGB PNG)");
  render_cmd->add_flag("--sensor-model", render_sensor, "apply the stereo sensor model (noise, missing edges)");

  SceneOptions run_scene;
  std::string policy = "heuristic";
  double duration_s = 120.0;
  int repeat = 1;
  bool json = false;
  auto* run_cmd = app.add_subcommand("run", "Box and Blocks loop: image, action, ... for a fixed robot time");
  run_scene.add_to(*run_cmd, "blocks", 40);
  run_cmd->add_option("--policy", policy, "policy")->check(CLI::IsMember({"random", "heuristic"}))->capture_default_str();
  run_cmd->add_option("--duration", duration_s, "robot time in seconds")->check(CLI::Range(1.0, 1e7))->capture_default_str();
  run_cmd->add_option("--repeat", repeat, "episodes with seeds seed, seed+1, ...; prints mean +- standard error")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  run_cmd->add_flag("--no-sensor-model", run_scene.no_sensor_model, "ideal depth images (no noise, no missing pixels)");
  run_cmd->add_flag("--json", json, "print the result as one JSON object on the last line");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);  // prints the message, which names the argument
    return 2;
  }
  try {
    if (render_cmd->parsed()) return render(render_scene, render_out, render_color, render_sensor);
    if (run_cmd->parsed()) return run(run_scene, policy, duration_s, repeat, json);
  } catch (const ConfigError& e) {
    std::cerr << "pickahead: configuration error: " << e.what() << std::endl;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "pickahead: error: " << e.what() << std::endl;
    return 1;
  }
  return 0;
}
