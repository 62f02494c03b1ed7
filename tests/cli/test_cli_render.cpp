// `pickahead render`.
#include "cli_test_util.hpp"

#include "pickahead/image/png_io.hpp"

namespace pickahead::test {
namespace {

TEST(CliRender, RenderWritesASixteenBitDepthImage) {
  const auto dir = temp_dir();
  const auto depth = dir / "depth.png", color = dir / "color.png";
  const Result r = run("render --objects mixed --count 5 --seed 2 --out " + depth.string() + " --color " + color.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto image = pickahead::read_depth_png(depth.string());
  EXPECT_EQ(image.width(), 196);
  EXPECT_EQ(image.height(), 305);
  EXPECT_DOUBLE_EQ(image.pixel_density(), 1000.0);
  const auto picture = pickahead::read_rgb_png(color.string());
  EXPECT_EQ(picture.width, image.width());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace pickahead::test
