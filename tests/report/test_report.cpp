#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <string>

#include "html.hpp"
#include "pickahead/report/report.hpp"
#include "report_fixture.hpp"

namespace pickahead {
namespace {

using testing::ReportFolders;

int count_of(const std::string& text, const std::string& what) {
  int n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST(ReportHtml, Base64MatchesTheStandardVectors) {
  EXPECT_EQ(report::base64(""), "");
  EXPECT_EQ(report::base64("M"), "TQ==");
  EXPECT_EQ(report::base64("Ma"), "TWE=");
  EXPECT_EQ(report::base64("Man"), "TWFu");
  EXPECT_EQ(report::base64(std::string("\xff\x00\x10", 3)), "/wAQ");
}

TEST(ReportHtml, NumbersCarryTheirStandardError) {
  const nlohmann::json j = {{"pph", 384.4}, {"pph_stderr", 12.6}, {"rate", 0.5}};
  EXPECT_EQ(report::with_error(j, "pph", 1.0, 0), "384 ± 13");
  EXPECT_EQ(report::with_error(j, "rate", 100.0, 1), "50.0");
  EXPECT_EQ(report::with_error(j, "missing"), "–");
}

TEST_F(ReportFolders, KnownExperimentsComeFirstAndUnknownOnesAreKept) {
  const auto outputs = read_experiment_outputs(in);
  ASSERT_EQ(outputs.size(), 2u);
  EXPECT_EQ(outputs[0].name, "box-and-blocks");  // the paper's order before the rest
  EXPECT_EQ(outputs[1].name, "my-new-experiment");
  ASSERT_EQ(outputs[0].pictures.size(), 1u);
  EXPECT_EQ(outputs[0].pictures[0].filename(), "scene.png");
}

TEST_F(ReportFolders, PageHasTheTablesThePlotsAndNothingFromTheNetwork) {
  const std::string html = render_report_html(read_experiment_outputs(in), ReportContext{});
  // Table I with mean ± standard error, the paired gain with its interval, the paper's column.
  EXPECT_NE(html.find("Table I (simulation)"), std::string::npos);
  EXPECT_NE(html.find("<b>384 ± 13</b>"), std::string::npos);
  EXPECT_NE(html.find("93.8 ± 2.5"), std::string::npos);
  EXPECT_NE(html.find("+42 ± 27 [-18, 102]"), std::string::npos);
  EXPECT_NE(html.find("97 % / 384"), std::string::npos);
  EXPECT_NE(html.find("Ablations"), std::string::npos);
  EXPECT_NE(html.find("Single &lt;M&gt;"), std::string::npos);  // labels are escaped
  EXPECT_EQ(html.find("Single <M>"), std::string::npos);
  // The unknown experiment: its numbers, its list as a table, its picture.
  EXPECT_NE(html.find("my-new-experiment"), std::string::npos);
  EXPECT_NE(html.find("0.500 ± 0.100"), std::string::npos);
  EXPECT_NE(html.find("<caption>table</caption>"), std::string::npos);
  // Pictures: the PNG, the SVG and the generated PPH bars, all embedded.
  EXPECT_EQ(count_of(html, "<img src=\"data:image/png;base64,"), 1);
  EXPECT_EQ(count_of(html, "<img src=\"data:image/svg+xml;base64,"), 2);
  EXPECT_EQ(count_of(html, "<img "), 3);
  EXPECT_FALSE(std::regex_search(html, std::regex(R"((src|href)="(https?:)?//)")));
  // Reproducibility: the command, the commit and the machine of the run.
  EXPECT_NE(html.find("pickahead experiment box-and-blocks --out x"), std::string::npos);
  EXPECT_NE(html.find("abc1234"), std::string::npos);
  EXPECT_NE(html.find("test cpu, 2 cores, test os"), std::string::npos);
}

TEST_F(ReportFolders, BrokenResultNamesItsFile) {
  std::ofstream(in / "custom" / "result.json") << "{\"experiment\": ";
  try {
    read_experiment_outputs(in);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find((in / "custom" / "result.json").string()), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_experiment_outputs(in / "missing"), std::runtime_error);
}

TEST_F(ReportFolders, WriteReportLeavesOnlyTheFinishedPage) {
  const auto file = write_report(read_experiment_outputs(in), ReportContext{}, root / "out");
  EXPECT_EQ(file, root / "out" / "index.html");
  EXPECT_TRUE(std::filesystem::is_regular_file(file));
  int entries = 0;  // no temporary file is left beside it
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(root / "out")) ++entries;
  EXPECT_EQ(entries, 1);
}

}  // namespace
}  // namespace pickahead
