// The report in a real browser: headless Chromium renders the page, every picture loads and the
// screenshot is not blank. Skipped where no Chromium is installed (scripts/install-deps --report).

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <iterator>
#include <regex>
#include <set>
#include <string>

#include "pickahead/image/png_codec.hpp"
#include "pickahead/report/report.hpp"
#include "report_fixture.hpp"

namespace pickahead {
namespace {

using testing::ReportFolders;

// PICKAHEAD_CHROMIUM, else the first of the usual names on the PATH; empty when there is none.
std::string chromium() {
  if (const char* given = std::getenv("PICKAHEAD_CHROMIUM"); given && *given) return given;
  for (const char* name : {"chromium", "chromium-browser", "google-chrome"}) {
    if (std::system(("command -v " + std::string(name) + " > /dev/null 2>&1").c_str()) == 0) return name;
  }
  return "";
}

std::string read_all(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST_F(ReportFolders, RendersInHeadlessChromiumWithEveryPictureLoaded) {
  const std::string browser = chromium();
  if (browser.empty()) GTEST_SKIP() << "no Chromium (scripts/install-deps --report installs it)";
  const auto page = write_report(read_experiment_outputs(in), ReportContext{}, root / "out");
  // A profile of its own, so that the test neither needs nor touches a user's; /tmp instead of a small
  // /dev/shm (containers).
  const std::string flags = " --headless --no-sandbox --disable-gpu --disable-dev-shm-usage --hide-scrollbars --user-data-dir=" +
                            (root / "profile").string() + " --window-size=1200,1600 ";
  const std::string url = "file://" + std::filesystem::absolute(page).string();
  const auto dom = root / "dom.html", shot = root / "shot.png";
  ASSERT_EQ(std::system(("timeout 120 " + browser + flags + "--dump-dom '" + url + "' > '" + dom.string() + "' 2> /dev/null").c_str()), 0);
  ASSERT_EQ(std::system(("timeout 120 " + browser + flags + "--screenshot='" + shot.string() + "' '" + url + "' > /dev/null 2>&1").c_str()), 0);

  // The page's script counted the pictures once loaded: all three (PNG, SVG, PPH bars).
  std::smatch images;
  const std::string dumped = read_all(dom);
  ASSERT_TRUE(std::regex_search(dumped, images, std::regex("data-images=\"(\\d+)/(\\d+)\""))) << "the page's script did not run";
  EXPECT_EQ(images[2].str(), "3");
  EXPECT_EQ(images[1].str(), images[2].str()) << "pictures that did not load";

  // Not blank: text, tables and plots leave many non-white pixels in several colours.
  const std::string bytes = read_all(shot);
  const RgbImage screenshot = decode_rgb_png({reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()});
  ASSERT_EQ(screenshot.width, 1200);
  std::size_t non_white = 0;
  std::set<std::uint32_t> colours;
  for (std::size_t p = 0; p + 2 < screenshot.rgb.size(); p += 3) {
    const std::uint8_t r = screenshot.rgb[p], g = screenshot.rgb[p + 1], b = screenshot.rgb[p + 2];
    if (r < 240 || g < 240 || b < 240) ++non_white;
    colours.insert(static_cast<std::uint32_t>(r) << 16 | static_cast<std::uint32_t>(g) << 8 | b);
  }
  EXPECT_GT(non_white, screenshot.rgb.size() / 3 / 50) << "less than 2 % of the screenshot is not white";
  EXPECT_GT(colours.size(), 20u);
}

}  // namespace
}  // namespace pickahead
