// The commands as a whole (src/cli/main.cpp, options.cpp): --help on every subcommand, and arguments or
// config files that are refused (exit 2, naming what is wrong).
#include <utility>

#include "cli_test_util.hpp"

namespace pickahead::test {
namespace {

TEST(Cli, HelpOnEverySubcommand) {
  for (const char* sub : {"", "render ", "run ", "collect ", "train manipulation ", "train transition ", "dataset info ",
                          "dataset curve ", "dataset export ", "eval grasp-rate ", "eval transition ", "predict ",
                          "experiment grasp-rate-vs-step ", "experiment planning ", "experiment box-and-blocks ", "experiment transition ", "experiment generalisation ",
                          "experiment calibration ", "experiment timing ",
                          "plan ", "report "}) {
    const Result r = run(std::string(sub) + "--help");
    EXPECT_EQ(r.exit_code, 0) << sub << r.output;
    EXPECT_NE(r.output.find("Usage"), std::string::npos) << r.output;
  }
  // The policies --help offers are the registry's.
  const Result run_help = run("run --help");
  for (const char* name : {"random", "heuristic", "single", "multiple"}) {
    EXPECT_NE(run_help.output.find(name), std::string::npos) << name << "\n" << run_help.output;
  }
}

TEST(Cli, BadArgumentsExitTwoNamingTheArgument) {
  const std::pair<const char*, const char*> cases[] = {
      {"run --objects bananas", "--objects"},
      {"run --count -3", "--count"},
      {"run --policy greedy", "--policy"},
      {"run --duration abc", "--duration"},
      {"render --objects blocks", "--out"},
      {"", "subcommand"},
      // Options that stand for config fields take their ranges from the config's schema.
      {"train manipulation --db /etc/hostname --out /dev/null --batch 1", "--batch"},
      {"collect --db /dev/null --rotations 0", "--rotations"},
      {"eval grasp-rate --policy greedy", "--policy"},
  };
  for (const auto& [arguments, named] : cases) {
    const Result r = run(arguments);
    EXPECT_EQ(r.exit_code, 2) << arguments << "\n" << r.output;
    EXPECT_NE(r.output.find(named), std::string::npos) << arguments << "\n" << r.output;
  }
}

TEST(Cli, BadConfigFileNamesTheField) {
  const auto path = temp_dir() / "bad.json";
  std::ofstream(path) << R"({"camera": {"pixel_densty": 500}})";
  const Result r = run("render --count 1 --out /dev/null --config " + path.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("camera.pixel_densty"), std::string::npos) << r.output;

  // Learned-policy settings: named before the model file is even read.
  const auto policy = temp_dir() / "policy.json";
  std::ofstream(policy) << R"({"failed_grasp_radius_m": -1})";
  const Result p = run("eval grasp-rate --policy single --model " + policy.string() + " --policy-config " + policy.string());
  EXPECT_EQ(p.exit_code, 2) << p.output;
  EXPECT_NE(p.output.find("failed_grasp_radius_m"), std::string::npos) << p.output;
  const Result baseline = run("run --policy heuristic --policy-config " + policy.string());
  EXPECT_EQ(baseline.exit_code, 2) << baseline.output;
  EXPECT_NE(baseline.output.find("--policy-config"), std::string::npos) << baseline.output;
}

}  // namespace
}  // namespace pickahead::test
