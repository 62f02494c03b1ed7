// Atomic file writes: the whole content or the old one, and no temporary files left.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

#include "pickahead/core/atomic_file.hpp"
#include "temp_dir.hpp"

namespace pickahead {
namespace {

using test::fresh_temp_dir;

std::string read(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::vector<std::string> names_in(const std::filesystem::path& dir) {
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) names.push_back(entry.path().filename().string());
  return names;
}

TEST(AtomicFile, WritesTheWholeContentAndLeavesNoTemporaryFile) {
  const auto dir = fresh_temp_dir("write");
  const auto file = dir / "sub" / "result.json";  // folders are created
  write_file_atomically(file, "first\n");
  EXPECT_EQ(read(file), "first\n");
  const std::string big(3 << 20, 'x');  // several write() calls' worth
  write_file_atomically(file, big);
  EXPECT_EQ(read(file), big);
  write_file_atomically(file, "");
  EXPECT_EQ(read(file), "");
  EXPECT_EQ(names_in(dir / "sub"), std::vector<std::string>{"result.json"});
  struct stat st {};
  ASSERT_EQ(::stat(file.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0644u);  // readable by others, as results are
  std::filesystem::remove_all(dir);
}

TEST(AtomicFile, AFailedWriteLeavesTheOldFile) {
  const auto dir = fresh_temp_dir("fail");
  const auto file = dir / "result.json";
  write_file_atomically(file, "old");
  // A folder in the way of the rename: the write fails, the temporary goes, nothing else changes.
  const auto blocked = dir / "blocked";
  std::filesystem::create_directories(blocked / "inside");
  EXPECT_THROW(write_file_atomically(blocked, "new"), std::runtime_error);
  EXPECT_EQ(read(file), "old");
  EXPECT_TRUE(std::filesystem::is_directory(blocked / "inside"));
  EXPECT_EQ(names_in(dir).size(), 2u);
  std::filesystem::remove_all(dir);
}

TEST(AtomicFile, NamesItsTemporaries) {
  EXPECT_TRUE(is_temporary_of("/a/partial.json.tmp.Ab12Cd", "/a/partial.json"));
  EXPECT_FALSE(is_temporary_of("/b/partial.json.tmp.Ab12Cd", "/a/partial.json"));
  EXPECT_FALSE(is_temporary_of("/a/partial.json", "/a/partial.json"));
  EXPECT_FALSE(is_temporary_of("/a/partial.json.tmp", "/a/partial.json"));
}

}  // namespace
}  // namespace pickahead
