// `pickahead experiment box-and-blocks` (Table I) and the report over its folder.
#include <iterator>

#include "cli_test_util.hpp"

namespace pickahead::test {
namespace {

// Table I's command on two baseline rows at toy sizes: the table, its files, resuming from the rows that
// are done, refusing rows of another setting, and the report over its folder.
TEST(CliBoxAndBlocks, BoxAndBlocksExperimentResumesAndFeedsTheReport) {
  const auto dir = temp_dir() / "experiments";
  std::filesystem::remove_all(dir);
  const auto out = dir / "box-and-blocks";
  const std::string command = "experiment box-and-blocks --rows '^(random|heuristic)$' --count 6 --duration 20 "
                              "--episodes 2 --seed 1000 --json --out " + out.string();
  const Result first = run(command);
  ASSERT_EQ(first.exit_code, 0) << first.output;
  const auto j = nlohmann::json::parse(last_line(first.output));
  EXPECT_EQ(j["experiment"], "box-and-blocks");
  ASSERT_EQ(j.at("rows").size(), 2u);
  EXPECT_EQ(j["rows"][0]["name"], "random");  // the paper's order
  EXPECT_EQ(j["rows"][1]["name"], "heuristic");
  EXPECT_EQ(j["rows"][1]["paper"]["pph"], 324.0);
  EXPECT_EQ(j["rows"][1]["summary"]["seeds"], nlohmann::json::array({1000, 1001}));
  EXPECT_TRUE(j.at("provenance").contains("commit"));
  for (const char* file : {"result.json", "pph.svg", "rows/random.json", "rows/heuristic.json", "rows/random.log"}) {
    EXPECT_TRUE(std::filesystem::exists(out / file)) << file;
  }

  // Resume: a finished row is read back, not run again (its changed figure shows up in the table).
  nlohmann::json heuristic = nlohmann::json::parse(std::ifstream(out / "rows/heuristic.json"));
  heuristic["pph"] = 12345.0;
  std::ofstream(out / "rows/heuristic.json") << heuristic.dump() << "\n";
  const Result again = run(command);
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(again.output.find("2 rows (2 done before)"), std::string::npos) << again.output;
  EXPECT_EQ(nlohmann::json::parse(last_line(again.output))["rows"][1]["summary"]["pph"], 12345.0);

  // Rows of another setting in the folder are an error, not a silent mix.
  const Result other = run("experiment box-and-blocks --rows '^random$' --count 6 --duration 20 --episodes 3 --out " +
                           out.string());
  EXPECT_EQ(other.exit_code, 1) << other.output;
  EXPECT_NE(other.output.find("another setting"), std::string::npos) << other.output;

  const Result report = run("report --in " + dir.string() + " --out " + (dir / "report").string());
  ASSERT_EQ(report.exit_code, 0) << report.output;
  std::ifstream page(dir / "report" / "index.html");
  const std::string html{std::istreambuf_iterator<char>(page), std::istreambuf_iterator<char>()};
  EXPECT_NE(html.find("Table I (simulation)"), std::string::npos);
  EXPECT_NE(html.find("80 % / 324"), std::string::npos);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace pickahead::test
