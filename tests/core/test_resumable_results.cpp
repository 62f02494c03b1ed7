// The store of finished items of a resumable run.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "pickahead/core/atomic_file.hpp"
#include "pickahead/core/resumable_results.hpp"
#include "temp_dir.hpp"

namespace pickahead {
namespace {

using test::fresh_temp_dir;

const nlohmann::json settings = {{"seed", 7}, {"episodes", 3}, {"model", "m.pt"}};

TEST(ResumableResults, KeepsItemsForARunWithTheSameSettings) {
  const auto dir = fresh_temp_dir("round-trip");
  const auto file = dir / "partial.json";
  {
    ResumableResults store(file, settings);
    EXPECT_EQ(store.opened(), ResumableResults::Opened::no_file);
    store.add("greedy/5", {{"actions", 4}, {"sequence", {"grasp", "shift"}}});
    store.add("greedy/6", {{"actions", 2.5}});
  }
  ResumableResults again(file, settings);
  EXPECT_EQ(again.opened(), ResumableResults::Opened::resumed);
  EXPECT_EQ(again.size(), 2u);
  ASSERT_TRUE(again.contains("greedy/5"));
  EXPECT_EQ((*again.find("greedy/5"))["sequence"][1], "shift");
  EXPECT_EQ((*again.find("greedy/6"))["actions"].get<double>(), 2.5);
  EXPECT_EQ(again.find("greedy/7"), nullptr);
  again.remove_file();
  EXPECT_FALSE(std::filesystem::exists(file));
  std::filesystem::remove_all(dir);
}

TEST(ResumableResults, IgnoresAFileOfOtherSettingsAndReplacesIt) {
  const auto dir = fresh_temp_dir("mismatch");
  const auto file = dir / "partial.json";
  ResumableResults(file, settings).add("0", {{"picks", 3}});
  nlohmann::json other = settings;
  other["seed"] = 8;
  ResumableResults store(file, other);
  EXPECT_EQ(store.opened(), ResumableResults::Opened::other_settings);
  EXPECT_EQ(store.size(), 0u);
  EXPECT_FALSE(store.contains("0"));
  store.add("1", {{"picks", 4}});
  const ResumableResults back(file, other);
  EXPECT_EQ(back.opened(), ResumableResults::Opened::resumed);
  EXPECT_FALSE(back.contains("0"));  // the other run's item is gone
  EXPECT_TRUE(back.contains("1"));
  EXPECT_EQ(ResumableResults(file, settings).opened(), ResumableResults::Opened::other_settings);
  std::filesystem::remove_all(dir);
}

TEST(ResumableResults, ATornTemporaryFileLeftBehindIsIgnored) {
  const auto dir = fresh_temp_dir("torn");
  const auto file = dir / "partial.json";
  ResumableResults(file, settings).add("0", {{"picks", 3}});
  // A write killed half-way: its temporary beside the file, cut in the middle of the JSON.
  const std::string full = nlohmann::json{{"settings", settings}, {"items", {{"0", {{"picks", 3}}}, {"1", 9}}}}.dump();
  std::ofstream(dir / "partial.json.tmp.k1lled") << full.substr(0, full.size() / 2);
  ASSERT_TRUE(is_temporary_of(dir / "partial.json.tmp.k1lled", file));
  ResumableResults store(file, settings);
  EXPECT_EQ(store.opened(), ResumableResults::Opened::resumed);
  EXPECT_EQ(store.size(), 1u);
  EXPECT_FALSE(store.contains("1"));
  store.add("1", {{"picks", 5}});
  EXPECT_EQ(ResumableResults(file, settings).size(), 2u);
  std::filesystem::remove_all(dir);
}

TEST(ResumableResults, AFileThatIsNotAStoreIsIgnored) {
  const auto dir = fresh_temp_dir("unreadable");
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "partial.json") << "{\"settings\": {\"seed\"";  // e.g. cut by an old, non-atomic writer
  EXPECT_EQ(ResumableResults(dir / "partial.json", settings).opened(), ResumableResults::Opened::unreadable);
  std::ofstream(dir / "partial.json") << "[1, 2]";
  EXPECT_EQ(ResumableResults(dir / "partial.json", settings).opened(), ResumableResults::Opened::unreadable);
  std::filesystem::remove_all(dir);
}

TEST(ResumableResults, TheFileIsNeverHalfWritten) {
  const auto dir = fresh_temp_dir("whole");
  const auto file = dir / "partial.json";
  ResumableResults store(file, settings);
  for (int k = 0; k < 20; ++k) {
    store.add(std::to_string(k), {{"records", nlohmann::json::array({k, k + 1, std::string(1000, 'r')})}});
    // After every item: the file is whole (it parses, with every item so far) and no temporary is left.
    std::ifstream in(file);
    const nlohmann::json j = nlohmann::json::parse(in);
    EXPECT_EQ(j["settings"], settings);
    EXPECT_EQ(j["items"].size(), static_cast<std::size_t>(k + 1));
    int entries = 0;
    for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(dir)) ++entries;
    EXPECT_EQ(entries, 1);
  }
  std::filesystem::remove_all(dir);
}

TEST(ResumableResults, WithoutAFileKeepsItemsInMemory) {
  ResumableResults store({}, settings);
  store.add("a", 1);
  EXPECT_TRUE(store.contains("a"));
  EXPECT_EQ(store.opened(), ResumableResults::Opened::no_file);
  store.remove_file();
}

}  // namespace
}  // namespace pickahead
