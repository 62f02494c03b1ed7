// pickahead run: the Box and Blocks Test, one episode or several with consecutive seeds.

#include <cstdio>
#include <iostream>
#include <memory>
#include <random>
#include <vector>

#include "command.hpp"
#include "options.hpp"
#include "pickahead/experiments/box_and_blocks.hpp"

namespace pickahead::cli {

namespace {

struct RunOptions {
  SceneOptions scene;
  PolicyOptions policy;
  double duration_s = 120.0;
  int repeat = 1;
  bool json = false;
};

int run(const RunOptions& o) {
  const RobotFactory robots = o.scene.robot_factory();
  const auto policy = make_policy(o.policy.name, o.policy.spec);  // the loop resets it for each episode
  std::vector<EpisodeResult> episodes;
  for (int r = 0; r < o.repeat; ++r) {
    const std::uint64_t seed = o.scene.seed + static_cast<std::uint64_t>(r);
    const auto robot = robots.make(seed);
    std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ULL);
    EpisodeLimits limits;
    limits.duration_s = o.duration_s;
    EpisodeResult result = run_episode(*robot, *policy, limits, rng);
    result.objects = o.scene.objects;
    result.count = o.scene.count;
    result.seed = seed;
    episodes.push_back(result);
    if (o.repeat > 1) {
      std::fprintf(stderr, "\r[%d/%d] seed %llu: %d picks, %.1f%% grasp rate", r + 1, o.repeat,
                   static_cast<unsigned long long>(seed), result.picks, 100 * result.grasp_rate());
      if (r + 1 == o.repeat) std::fprintf(stderr, "\n");
    }
  }
  std::cout << summary_table(episodes);
  if (o.json) std::cout << summary_json(episodes).dump() << std::endl;
  return 0;
}

}  // namespace

void add_run_command(CLI::App& app, Commands& commands) {
  auto options = std::make_shared<RunOptions>();
  auto* cmd = app.add_subcommand("run", "Box and Blocks loop: image, action, ... for a fixed robot time");
  options->scene.add_to(*cmd, "blocks", 40);
  options->policy.add_to(*cmd, "heuristic");
  cmd->add_option("--duration", options->duration_s, "robot time in seconds")->check(CLI::Range(1.0, 1e7))->capture_default_str();
  cmd->add_option("--repeat", options->repeat, "episodes with seeds seed, seed+1, ...; prints mean +- standard error")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  add_json_flag(*cmd, options->json);
  commands.push_back({cmd, [options](const Invocation&) { return run(*options); }});
}

}  // namespace pickahead::cli
