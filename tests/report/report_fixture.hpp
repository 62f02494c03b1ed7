#pragma once
// Tiny experiment folders for the report tests: a Table I with two rows and a picture, and an
// experiment the report does not know.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <nlohmann/json.hpp>

#include "pickahead/image/png_codec.hpp"

namespace pickahead::testing {

class ReportFolders : public ::testing::Test {
 protected:
  void SetUp() override {
    std::mt19937_64 rng(std::random_device{}());
    root = std::filesystem::temp_directory_path() / ("pickahead-report-" + std::to_string(rng()));
    in = root / "in";
    std::filesystem::create_directories(in / "table-one");
    std::filesystem::create_directories(in / "custom");
    const nlohmann::json summary = {{"grasp_rate", 0.938}, {"grasp_rate_stderr", 0.025}, {"picks", 12.8},
                                    {"picks_stderr", 0.4}, {"images", 14.0}, {"blind_grasps", 0.0},
                                    {"pph", 384.0}, {"pph_stderr", 13.0}, {"objects_lost", 1}};
    nlohmann::json predicted = summary;
    predicted["pph"] = 426.0;
    predicted["pph_stderr"] = 28.0;
    predicted["blind_grasps"] = 11.2;
    const nlohmann::json table_one = {
        {"experiment", "box-and-blocks"},
        {"objects", "blocks"},
        {"count", 40},
        {"duration_s", 120},
        {"seed", 1000},
        {"episodes", 10},
        {"command", "pickahead experiment box-and-blocks --out x"},
        {"provenance", {{"commit", "abc1234"}, {"machine", {{"cpu", "test cpu"}, {"cores", 2}, {"os", "test os"}}},
                        {"time_utc", "2026-12-18T00:00:00Z"}}},
        {"rows",
         {{{"name", "single"}, {"label", "Single <M>"}, {"summary", summary}, {"paper", {{"grasp_rate", 0.97}, {"pph", 384}}}},
          {{"name", "single-prediction"},
           {"label", "Single, Prediction"},
           {"summary", predicted},
           {"gain", {{"pairs", 10}, {"mean", 42.0}, {"stderr", 27.0}, {"ci95", {-18.0, 102.0}}}}},
          {{"name", "k2"}, {"label", "K = 2"}, {"group", "ablation"}, {"summary", predicted}}}}};
    std::ofstream(in / "table-one" / "result.json") << table_one.dump();
    RgbImage picture{8, 4, std::vector<std::uint8_t>(8 * 4 * 3, 200)};
    const auto png = encode_rgb_png(picture);
    std::ofstream(in / "table-one" / "scene.png", std::ios::binary)
        .write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
    std::ofstream(in / "custom" / "result.json")
        << nlohmann::json{{"experiment", "my-new-experiment"}, {"answer", 42}, {"rate", 0.5}, {"rate_stderr", 0.1},
                          {"table", {{{"step", 0}, {"value", 1.5}}, {{"step", 1}, {"value", 2.5}}}}}
               .dump();
    std::ofstream(in / "custom" / "plot.svg")
        << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"40\" height=\"20\"><rect width=\"40\" height=\"20\" "
           "fill=\"red\"/></svg>";
  }
  void TearDown() override { std::filesystem::remove_all(root); }

  std::filesystem::path root, in;
};

}  // namespace pickahead::testing
