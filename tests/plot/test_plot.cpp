#include <gtest/gtest.h>

#include <string>

#include "pickahead/plot/plot.hpp"

namespace pickahead {
namespace {

int count_of(const std::string& text, const std::string& what) {
  int n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST(BarChart, OneBarPerValueWithErrorBarsReferencesAndEscapedLabels) {
  const std::vector<Bar> bars = {{"single", 384, 13, 384.0}, {"a < b", 426, 0, std::nullopt}, {"zero", 0, 5, 100.0}};
  BarChartOptions options;
  options.title = "PPH";
  options.reference_label = "paper";
  const std::string svg = bar_chart_svg(bars, options);
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_EQ(count_of(svg, "<rect x=\"230.0\""), 3);  // the bars start at the axis
  EXPECT_EQ(count_of(svg, "stroke=\"#333\""), 2);     // error bars only where there is an error
  EXPECT_EQ(count_of(svg, "stroke-width=\"3\""), 3);  // two references and the legend's tick
  EXPECT_NE(svg.find("a &lt; b"), std::string::npos);
  EXPECT_EQ(svg.find("a < b"), std::string::npos);
}

TEST(BarChart, LongestBarEndsInsideTheAxis) {
  BarChartOptions options;
  options.width_px = 530;  // plot area: 230 .. 470 px
  const std::string svg = bar_chart_svg({{"a", 95, 0, std::nullopt}, {"b", 50, 0, std::nullopt}}, options);
  // The axis ends at 100 (a nice step above 95); bar a is 95 % of the 240 px plot area wide.
  EXPECT_NE(svg.find("width=\"228.0\""), std::string::npos) << svg;
  EXPECT_NE(svg.find(">100</text>"), std::string::npos);
}

TEST(BarChart, LongLabelsAreShortenedToFitBesideTheAxis) {
  const std::string svg = bar_chart_svg({{"no new image after a failed blind grasp, α = 0", 10, 0, std::nullopt},
                                         {"α = 16", 5, 0, std::nullopt}},
                                        {});
  EXPECT_NE(svg.find("no new image after a failed blind\u2026"), std::string::npos) << svg;
  EXPECT_NE(svg.find(">α = 16<"), std::string::npos);  // short ones (multi-byte too) as they are
}

}  // namespace
}  // namespace pickahead
