#include <gtest/gtest.h>

#include <cmath>

#include "pickahead/experiments/box_and_blocks.hpp"

namespace pickahead {
namespace {

// A scripted robot: every grasp succeeds and moves one object until its bin is empty, so the loop's
// bookkeeping (time, picks, images, bin switches) has known answers.
class ScriptedRobot final : public Robot {
 public:
  explicit ScriptedRobot(int objects_in_bin0) : objects_{objects_in_bin0, 0} {}
  int bin_count() const override { return 2; }
  BinGeometry bin(int index) const override {
    BinGeometry b;
    b.center_x_m = index == 0 ? -0.1 : 0.1;
    return b;
  }
  OrthographicImage take_image(int bin_index) override {
    time_s_ += model_.image_s;
    const BinGeometry b = bin(bin_index);
    OrthographicImage image(196, 305, 1000.0, 0.22, 0.41, {b.center_x_m, b.center_y_m, 0.35, 0.0});
    for (float& d : image.data()) d = 0.35f;
    // One 2.5 cm cube in the middle while the bin holds anything.
    if (objects_[static_cast<std::size_t>(bin_index)] > 0) {
      for (int v = 140; v < 165; ++v) {
        for (int u = 86; u < 111; ++u) image.at(u, v) = 0.325f;
      }
    }
    return image;
  }
  Outcome execute(const Action& action) override {
    Outcome o;
    o.robot_time_s = model_.cost_of(action.primitive);
    time_s_ += o.robot_time_s;
    auto& here = objects_[static_cast<std::size_t>(action.bin)];
    if (is_grasp(action.primitive) && here > 0) {
      --here;
      ++objects_[static_cast<std::size_t>(1 - action.bin)];
      o.reward = 1.0;
      o.objects_moved_to_other_bin = 1;
    }
    return o;
  }
  double robot_time_s() const override { return time_s_; }
  const RobotTimeModel& time_model() const override { return model_; }

 private:
  std::array<int, 2> objects_;
  RobotTimeModel model_;
  double time_s_ = 0.0;
};

TEST(RunEpisode, CountsPicksImagesAndTimeOfAScriptedRobot) {
  ScriptedRobot robot(3);
  HeuristicPolicy policy;
  std::mt19937_64 rng(1);
  EpisodeLimits limits;
  limits.duration_s = 120.0;
  const EpisodeResult r = run_episode(robot, policy, limits, rng);
  // Each pick costs an image (2.5 s) and a grasp (6.5 s): 13 picks fit into 120 s (117 s), with switches
  // after 3 picks costing one image each.
  EXPECT_EQ(r.grasp_attempts, r.grasp_successes);
  EXPECT_GE(r.bin_switches, 3);
  EXPECT_EQ(r.images, r.grasp_attempts + r.bin_switches);
  EXPECT_LE(r.robot_time_s, 120.0);
  EXPECT_DOUBLE_EQ(r.robot_time_s, r.images * 2.5 + r.grasp_attempts * 6.5);
  EXPECT_EQ(r.picks, r.grasp_attempts);
  EXPECT_DOUBLE_EQ(r.pph(), r.picks * 30.0);
  EXPECT_GT(r.picks, 9);
}

TEST(MeanStderr, KnownAnswers) {
  const auto m = mean_stderr({1.0, 2.0, 3.0, 4.0});
  EXPECT_DOUBLE_EQ(m.mean, 2.5);
  // sample standard deviation sqrt(5/3), divided by sqrt(4)
  EXPECT_NEAR(m.stderr_, std::sqrt(5.0 / 3.0) / 2.0, 1e-12);
  EXPECT_DOUBLE_EQ(mean_stderr({7.0}).stderr_, 0.0);
}

TEST(SummaryJson, HasTheFieldsScriptsReadAndAggregates) {
  EpisodeResult a, b;
  a.policy = b.policy = "heuristic";
  a.duration_s = b.duration_s = 120;
  a.picks = 10;
  b.picks = 12;
  a.grasp_attempts = b.grasp_attempts = 12;
  a.grasp_successes = 10;
  b.grasp_successes = 12;
  const auto one = summary_json({a});
  for (const char* key : {"policy", "objects", "count", "seed", "picks", "grasp_attempts", "grasp_rate", "shifts",
                          "images", "robot_time_s", "pph", "wall_time_s"}) {
    EXPECT_TRUE(one.contains(key)) << key;
  }
  const auto both = summary_json({a, b});
  EXPECT_DOUBLE_EQ(both["picks"].get<double>(), 11.0);
  EXPECT_DOUBLE_EQ(both["pph"].get<double>(), 330.0);
  EXPECT_DOUBLE_EQ(both["pph_stderr"].get<double>(), 30.0);
  EXPECT_EQ(both["runs"].size(), 2u);
  EXPECT_NE(summary_table({a, b}).find("mean +- standard error over 2 episodes"), std::string::npos);
}

}  // namespace
}  // namespace pickahead
