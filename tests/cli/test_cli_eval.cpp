// `pickahead eval`.
#include "cli_test_util.hpp"

#include "pickahead/image/png_io.hpp"

namespace pickahead::test {
namespace {

TEST(CliEval, GraspRateFailuresArePicturedAndListed) {
  const auto dir = temp_dir() / "failures";
  const Result r = run("eval grasp-rate --policy random --objects blocks --count 4 --grasps 2 --episodes 1 --seed 3 "
                       "--no-sensor-model --json --failures " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto summary = nlohmann::json::parse(last_line(r.output));
  const int failed = summary["attempts"].get<int>() - summary["successes"].get<int>();
  ASSERT_GT(failed, 0) << "random grasps on 4 blocks should fail some of the time";
  std::ifstream list_file(dir / "failures.json");
  const auto list = nlohmann::json::parse(list_file);
  ASSERT_EQ(static_cast<int>(list.size()), failed);
  for (const auto& f : list) {
    EXPECT_TRUE(std::filesystem::exists(dir / f["picture"].get<std::string>())) << f.dump();
    EXPECT_TRUE(f.contains("z_m") && f.contains("physics_reset")) << f.dump();
  }
  const auto grid = pickahead::read_rgb_png((dir / "failures.png").string());
  const auto one = pickahead::read_rgb_png((dir / list.front()["picture"].get<std::string>()).string());
  EXPECT_GE(grid.width, 8 * one.width);  // rows of eight
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace pickahead::test
