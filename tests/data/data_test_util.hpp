#pragma once
// Shared helpers of the dataset tests: a temporary directory per test, depth images that look like a
// bin seen from above, action records, and raw SQL for forging databases the API would never write.

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "pickahead/data/dataset.hpp"
#include "postgres_test_server.hpp"
#include "pickahead/image/orthographic_image.hpp"

namespace pickahead::test {

namespace fs = std::filesystem;

// A fresh directory per test, removed afterwards.
class DataTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    directory_ = fs::temp_directory_path() / ("pickahead_data_" + std::string(info->test_suite_name()) + "_" +
                                              info->name() + "_" + std::to_string(std::random_device{}()));
    fs::create_directories(directory_);
  }
  void TearDown() override { fs::remove_all(directory_); }
  std::string path(const std::string& name) const { return (directory_ / name).string(); }
  const fs::path& directory() const { return directory_; }

 private:
  fs::path directory_;
};

// A test that runs once per engine (INSTANTIATE_TEST_SUITE_P with engine_values() and engine_name):
// location(name) is a new dataset location, a file in the test's directory or a fresh database on the
// test server. The PostgreSQL instance is skipped outside CTest (no server).
class AnyEngine : public DataTest, public ::testing::WithParamInterface<DatasetEngine> {
 protected:
  void SetUp() override {
    DataTest::SetUp();
    if (GetParam() == DatasetEngine::postgresql) {
      server_ = test_postgres_uri();
      if (!server_) GTEST_SKIP() << "no PostgreSQL test server: run through ctest (fixture postgres)";
    }
  }
  std::string location(const std::string& name) const {
    if (GetParam() == DatasetEngine::sqlite) return path(name + ".db");
    return create_test_database(*server_);
  }
  bool is_sqlite() const { return GetParam() == DatasetEngine::sqlite; }

 private:
  std::optional<std::string> server_;
};

inline auto engine_values() { return ::testing::Values(DatasetEngine::sqlite, DatasetEngine::postgresql); }
inline const char* engine_label(DatasetEngine engine) {
  return engine == DatasetEngine::sqlite ? "sqlite" : "postgresql";
}
inline std::string engine_name(const ::testing::TestParamInfo<DatasetEngine>& info) { return engine_label(info.param); }

// The camera geometry of the sim's default bin camera: 196 x 305 px at 1000 px/m (about 0.2 x 0.3 m).
inline constexpr int bin_image_width = 196;
inline constexpr int bin_image_height = 305;

// A bin floor at 0.35 m depth with a few boxes on it, a strip of missing pixels (as a real camera has
// near edges) and a little noise, so that the PNG sees realistic structure.
inline OrthographicImage make_bin_image(std::uint32_t seed, int width = bin_image_width,
                                        int height = bin_image_height) {
  OrthographicImage image(width, height, 1000.0, 0.22, 0.41, CameraPose{0.1 * seed, -0.2, 0.35, 0.01 * seed});
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, 0.0004f);
  std::uniform_int_distribution<int> u_pick(0, width - 1);
  std::uniform_int_distribution<int> v_pick(0, height - 1);
  std::uniform_real_distribution<float> box_height(0.01f, 0.05f);
  for (float& d : image.data()) d = 0.35f + noise(rng);
  for (int box = 0; box < 6; ++box) {
    const int u0 = u_pick(rng);
    const int v0 = v_pick(rng);
    const float top = 0.35f - box_height(rng);
    for (int v = v0; v < std::min(height, v0 + 30); ++v) {
      for (int u = u0; u < std::min(width, u0 + 25); ++u) image.at(u, v) = top + noise(rng);
    }
  }
  for (int v = 0; v < height; ++v) image.at(0, v) = 0.0f;  // no measurement
  return image;
}

inline ActionRecord make_record(std::int64_t episode_id, int step, Primitive primitive = Primitive::grasp_050,
                                double reward = 0.0) {
  ActionRecord record;
  record.episode_id = episode_id;
  record.step = step;
  record.action.pose = {0.01 * step, -0.02, 0.015, 0.1 * step};
  record.action.primitive = primitive;
  record.action.bin = step % 2;
  record.outcome.reward = reward;
  record.outcome.final_opening_m = reward > 0.5 ? 0.03 : 0.0;
  record.outcome.robot_time_s = 5.0;
  record.cumulative_robot_time_s = 5.0 * (step + 1);
  record.policy = "random";
  return record;
}

inline EpisodeInfo make_episode_info() {
  EpisodeInfo info;
  info.object_set = "blocks";
  info.object_count = 40;
  info.seed = 7;
  info.policy = "random";
  return info;
}

// Runs SQL on a database file directly, bypassing the Dataset API.
inline void exec_sql(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  if (sqlite3_open(path.c_str(), &db) != SQLITE_OK) {
    sqlite3_close(db);
    throw std::runtime_error("cannot open " + path);
  }
  char* message = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &message);
  const std::string text = message != nullptr ? message : "";
  sqlite3_free(message);
  sqlite3_close(db);
  if (rc != SQLITE_OK) throw std::runtime_error("SQL failed: " + text);
}

// The first column of the first row of a query, as text ("" when there is no row).
inline std::string query_text(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  std::string result;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
    sqlite3_stmt* statement = nullptr;
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &statement, nullptr) == SQLITE_OK &&
        sqlite3_step(statement) == SQLITE_ROW && sqlite3_column_text(statement, 0) != nullptr) {
      result = reinterpret_cast<const char*>(sqlite3_column_text(statement, 0));
    }
    sqlite3_finalize(statement);
  }
  sqlite3_close(db);
  return result;
}

// The message of the std::runtime_error that `f` throws; fails the test when it throws nothing.
template <typename F>
std::string runtime_error_message(F&& f) {
  try {
    f();
  } catch (const std::runtime_error& error) {
    return error.what();
  }
  ADD_FAILURE() << "expected a std::runtime_error";
  return "";
}

}  // namespace pickahead::test

namespace pickahead {
// How GoogleTest prints the engine parameter (found by argument-dependent lookup).
inline void PrintTo(DatasetEngine engine, std::ostream* out) { *out << test::engine_label(engine); }
}  // namespace pickahead
