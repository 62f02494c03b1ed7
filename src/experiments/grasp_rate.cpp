#include "pickahead/experiments/grasp_rate.hpp"

#include <algorithm>
#include <cmath>

#include "pickahead/agent/acting_loop.hpp"
#include "pickahead/image/colormap.hpp"
#include "pickahead/robot/gripper.hpp"
#include "pickahead/stats/summary.hpp"

namespace pickahead {

int GraspRateResult::attempts() const {
  int n = 0;
  for (const auto& e : episodes) n += e.attempts;
  return n;
}

int GraspRateResult::successes() const {
  int n = 0;
  for (const auto& e : episodes) n += e.successes;
  return n;
}

double GraspRateResult::grasp_rate() const { return attempts() ? static_cast<double>(successes()) / attempts() : 0.0; }

nlohmann::json GraspRateResult::to_json() const {
  std::vector<double> rates;
  nlohmann::json runs = nlohmann::json::array();
  for (const auto& e : episodes) {
    rates.push_back(e.grasp_rate());
    runs.push_back({{"seed", e.seed}, {"attempts", e.attempts}, {"successes", e.successes}, {"shifts", e.shifts},
                    {"picks", e.picks}, {"physics_resets", e.physics_resets}, {"grasp_rate", e.grasp_rate()}});
  }
  const stats::MeanStderr m = stats::mean_stderr(rates);
  return {{"policy", policy},       {"episodes", episodes.size()},      {"attempts", attempts()},
          {"successes", successes()}, {"grasp_rate", grasp_rate()},     {"grasp_rate_episode_mean", m.mean},
          {"grasp_rate_stderr", m.stderr_}, {"runs", runs}};
}

namespace {

// Hands every executed grasp to GraspRateConfig::on_grasp.
class GraspReporter final : public LoopObserver {
 public:
  GraspReporter(const GraspRateConfig& config, std::uint64_t seed) : config_(config), seed_(seed) {}
  void on_step(const Step& step) override {
    if (!config_.on_grasp || !is_grasp(step.choice.action.primitive)) return;
    config_.on_grasp({seed_, step.index, &step.before->image, step.choice.action, step.outcome,
                      step.choice.estimated_reward});
  }

 private:
  const GraspRateConfig& config_;
  std::uint64_t seed_;
};

}  // namespace

LoopSettings grasp_rate_loop_settings(int grasps, int max_actions) {
  LoopSettings settings;
  settings.bins = {0};
  settings.max_actions = max_actions;
  settings.stop_after_grasp_successes = grasps;
  return settings;
}

GraspRateResult run_grasp_rate(const RobotFactory& robots, Policy& policy, const GraspRateConfig& config) {
  GraspRateResult result;
  result.policy = policy.name();
  const LoopSettings settings = grasp_rate_loop_settings(config.grasps, config.max_actions);
  for (int e = 0; e < config.episodes; ++e) {
    const std::uint64_t seed = config.seed + static_cast<std::uint64_t>(e);
    const std::unique_ptr<Robot> robot = robots.make(seed);
    std::mt19937_64 rng(seed ^ 0x2545f4914f6cdd1dULL);
    GraspReporter reporter(config, seed);
    const LoopResult loop = run_acting_loop(*robot, policy, settings, rng, &reporter);
    GraspRateEpisode episode;
    episode.seed = seed;
    episode.attempts = loop.grasp_attempts;
    episode.successes = loop.grasp_successes;
    episode.shifts = loop.shifts;
    episode.picks = loop.picks;
    episode.physics_resets = loop.physics_resets;
    result.episodes.push_back(episode);
    if (config.on_episode) config.on_episode(result.episodes.back());
  }
  return result;
}

RgbImage grasp_picture(const OrthographicImage& image, const Action& grasp, double side_m, int size_px) {
  if (!is_grasp(grasp.primitive)) throw std::invalid_argument("grasp_picture: " + std::string(to_string(grasp.primitive)) + " is not a grasp");
  // The window frame's x axis is the gripper's closing direction (orthographic_image.hpp).
  const WindowPose pose{image.world_to_image(grasp.pose.x, grasp.pose.y), grasp.pose.a - image.camera().a};
  const std::vector<float> depth = crop_window(image, pose, side_m, size_px);
  // Grey stretched over the window's own depth range (nearer brighter), no measurement black.
  float nearest = 1e9f, farthest = 0.0f;
  for (const float d : depth) {
    if (d <= 0.0f) continue;
    nearest = std::min(nearest, d);
    farthest = std::max(farthest, d);
  }
  const float range = std::max(farthest - nearest, 1e-3f);
  RgbImage picture{size_px, size_px, std::vector<std::uint8_t>(depth.size() * 3, 0)};
  for (std::size_t k = 0; k < depth.size(); ++k) {
    if (depth[k] <= 0.0f) continue;
    const auto level = static_cast<std::uint8_t>(40 + std::lround(215.0f * (farthest - depth[k]) / range));
    picture.rgb[3 * k] = picture.rgb[3 * k + 1] = picture.rgb[3 * k + 2] = level;
  }
  const double px_per_m = size_px / side_m;
  const auto to_px = [&](double offset_m) { return static_cast<int>(std::lround(size_px / 2.0 + offset_m * px_per_m)); };
  const auto put = [&](int u, int v, std::array<std::uint8_t, 3> colour) {
    if (u < 0 || v < 0 || u >= size_px || v >= size_px) return;
    std::copy(colour.begin(), colour.end(), picture.rgb.begin() + 3 * (static_cast<std::ptrdiff_t>(v) * size_px + u));
  };
  const auto outline = [&](double x0, double x1, double y0, double y1, std::array<std::uint8_t, 3> colour) {
    const int u0 = to_px(x0), u1 = to_px(x1), v0 = to_px(y0), v1 = to_px(y1);
    for (int u = u0; u <= u1; ++u) put(u, v0, colour), put(u, v1, colour);
    for (int v = v0; v <= v1; ++v) put(u0, v, colour), put(u1, v, colour);
  };
  constexpr std::array<std::uint8_t, 3> red{230, 30, 30};
  constexpr std::array<std::uint8_t, 3> green{40, 200, 40};
  const double half_opening = pre_shaped_opening_m(grasp.primitive) / 2;
  const double t = GripperGeometry::finger_half_thickness_m;
  const double w = GripperGeometry::finger_half_width_m;
  for (const double side : {-1.0, 1.0}) {
    const double inner = side * half_opening;
    const double outer = side * (half_opening + 2 * t);
    outline(std::min(inner, outer), std::max(inner, outer), -w, w, red);
  }
  for (int d = -2; d <= 2; ++d) put(to_px(0) + d, to_px(0), green), put(to_px(0), to_px(0) + d, green);
  return picture;
}

}  // namespace pickahead
