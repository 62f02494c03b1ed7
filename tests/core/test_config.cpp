#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "pickahead/core/config.hpp"

namespace pickahead {
namespace {

using nlohmann::json;

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// A config of two levels: {"rate": double in [0, 10], "count": int in [1, 5], "on": bool, "name": string,
// "camera": {"pixel_density": double in [50, 5000], "lens": {"focal": double in [0, 1]}}}.
struct Settings {
  double rate = 1.5;
  int count = 2;
  bool on = false;
  std::string name = "default";
  double pixel_density = 1000.0;
  double focal = 0.5;
};

Settings read_settings(const json& j, const std::string& path = "") {
  Settings s;
  ConfigReader root(j, path);
  root.read("rate", s.rate, 0.0, 10.0);
  root.read("count", s.count, 1, 5);
  root.read("on", s.on);
  root.read("name", s.name);
  root.read_object("camera", [&](ConfigReader& camera) {
    camera.read("pixel_density", s.pixel_density, 50.0, 5000.0);
    camera.read_object("lens", [&](ConfigReader& lens) { lens.read("focal", s.focal, 0.0, 1.0); });
  });
  root.reject_unknown_fields();
  return s;
}

// The ConfigError message for reading `text`, or "" when reading succeeds. Other exceptions fail the test.
std::string config_error(const std::string& text, const std::string& path = "") {
  try {
    read_settings(json::parse(text), path);
  } catch (const ConfigError& error) {
    return error.what();
  }
  return "";
}

TEST(ConfigReader, AbsentFieldsKeepTheirDefaults) {
  const Settings s = read_settings(json::parse("{}"));
  EXPECT_EQ(s.rate, 1.5);
  EXPECT_EQ(s.count, 2);
  EXPECT_FALSE(s.on);
  EXPECT_EQ(s.name, "default");
  EXPECT_EQ(s.pixel_density, 1000.0);
  const Settings t = read_settings(json::parse(R"({"camera": {}})"));
  EXPECT_EQ(t.pixel_density, 1000.0);
  EXPECT_EQ(t.focal, 0.5);
}

TEST(ConfigReader, ReadsEveryType) {
  const Settings s = read_settings(json::parse(
      R"({"rate": 2.25, "count": 5, "on": true, "name": "x y", "camera": {"pixel_density": 50, "lens": {"focal": 1}}})"));
  EXPECT_EQ(s.rate, 2.25);
  EXPECT_EQ(s.count, 5);
  EXPECT_TRUE(s.on);
  EXPECT_EQ(s.name, "x y");
  EXPECT_EQ(s.pixel_density, 50.0);  // an integer is a number; the range bounds are inclusive
  EXPECT_EQ(s.focal, 1.0);
}

TEST(ConfigReader, TypeErrorsNameTheFieldPath) {
  std::string m = config_error(R"({"rate": "fast"})");
  EXPECT_TRUE(contains(m, "rate must be a number")) << m;
  EXPECT_TRUE(contains(m, "\"fast\"")) << m;
  m = config_error(R"({"count": 2.5})");
  EXPECT_TRUE(contains(m, "count must be an integer")) << m;
  m = config_error(R"({"count": 3.0})");  // a JSON float is not an integer even when it is whole
  EXPECT_TRUE(contains(m, "count must be an integer")) << m;
  m = config_error(R"({"on": 1})");
  EXPECT_TRUE(contains(m, "on must be true or false")) << m;
  m = config_error(R"({"name": 7})");
  EXPECT_TRUE(contains(m, "name must be a string")) << m;
  m = config_error(R"({"camera": {"pixel_density": [1000]}})");
  EXPECT_TRUE(contains(m, "camera.pixel_density must be a number")) << m;
  m = config_error(R"({"camera": {"lens": {"focal": null}}})");
  EXPECT_TRUE(contains(m, "camera.lens.focal must be a number")) << m;
  m = config_error(R"({"camera": 3})");
  EXPECT_TRUE(contains(m, "camera must be a JSON object")) << m;
  m = config_error(R"({"camera": {"lens": "wide"}})");
  EXPECT_TRUE(contains(m, "camera.lens must be a JSON object")) << m;
}

TEST(ConfigReader, RangeErrorsNameTheFieldPathAndValue) {
  std::string m = config_error(R"({"rate": -0.5})");
  EXPECT_TRUE(contains(m, "rate = -0.5 is outside [0")) << m;
  m = config_error(R"({"rate": 10.001})");
  EXPECT_TRUE(contains(m, "rate = 10.001")) << m;
  m = config_error(R"({"count": 0})");
  EXPECT_TRUE(contains(m, "count = 0 is outside [1, 5]")) << m;
  m = config_error(R"({"count": 6})");
  EXPECT_TRUE(contains(m, "count = 6")) << m;
  // Larger than an int: must be a range error, not a silent wrap-around.
  m = config_error(R"({"count": 4294967297})");
  EXPECT_TRUE(contains(m, "count = 4294967297")) << m;
  m = config_error(R"({"count": -4294967295})");
  EXPECT_TRUE(contains(m, "count = -4294967295")) << m;
  m = config_error(R"({"camera": {"pixel_density": 3}})");
  EXPECT_TRUE(contains(m, "camera.pixel_density = 3 is outside")) << m;
  m = config_error(R"({"camera": {"lens": {"focal": 2}}})");
  EXPECT_TRUE(contains(m, "camera.lens.focal = 2")) << m;
  EXPECT_EQ(config_error(R"({"rate": 0, "count": 1})"), "");
  EXPECT_EQ(config_error(R"({"rate": 10, "count": 5})"), "");
}

TEST(ConfigReader, UnknownFieldsNameTheFieldPath) {
  std::string m = config_error(R"({"camera": {"pixel_densty": 1000}})");
  EXPECT_TRUE(contains(m, "unknown config field camera.pixel_densty")) << m;
  m = config_error(R"({"rat": 1})");
  EXPECT_TRUE(contains(m, "unknown config field rat")) << m;
  m = config_error(R"({"camera": {"lens": {"focus": 0.1}}})");
  EXPECT_TRUE(contains(m, "unknown config field camera.lens.focus")) << m;
  // A reader with a path prefixes every field with it.
  m = config_error(R"({"camera": {"pixel_densty": 1000}})", "sim");
  EXPECT_TRUE(contains(m, "unknown config field sim.camera.pixel_densty")) << m;
  m = config_error(R"({"count": "many"})", "sim");
  EXPECT_TRUE(contains(m, "sim.count must be an integer")) << m;
}

TEST(ConfigReader, KnownFieldsThatAreAbsentAreNotUnknown) {
  EXPECT_EQ(config_error(R"({"name": "n"})"), "");
  // A field that was read is known even when its value is rejected later by someone else.
  const json object = json::parse(R"({"a": 1, "b": 2})");  // the reader keeps a reference to it
  ConfigReader reader(object, "root");
  int a = 0;
  reader.read("a", a, 0, 10);
  EXPECT_THROW(reader.reject_unknown_fields(), ConfigError);
  int b = 0;
  reader.read("b", b, 0, 10);
  EXPECT_NO_THROW(reader.reject_unknown_fields());
  EXPECT_EQ(a, 1);
  EXPECT_EQ(b, 2);
}

TEST(ConfigReader, RootMustBeAnObject) {
  EXPECT_THROW(ConfigReader(json::parse("[1, 2]"), ""), ConfigError);
  try {
    ConfigReader(json::parse("42"), "");
    FAIL() << "no ConfigError";
  } catch (const ConfigError& error) {
    EXPECT_TRUE(contains(error.what(), "(root)")) << error.what();
  }
}

TEST(ConfigReader, FailedReadLeavesTheValueUnchanged) {
  const json object = json::parse(R"({"x": 99.0})");
  ConfigReader reader(object, "");
  double x = 1.0;
  EXPECT_THROW(reader.read("x", x, 0.0, 10.0), ConfigError);
  EXPECT_EQ(x, 1.0);
}

struct Counted {
  int count = 3;
  int other = 4;
  void read(ConfigReader& reader) { reader.read("count", count, 0, 9); }
};

TEST(ReadConfig, ReadsIntoTheGivenConfigAndRejectsUnknownFields) {
  const Counted read = read_config<Counted>(json::parse(R"({"count": 7})"), "counted");
  EXPECT_EQ(read.count, 7);
  EXPECT_EQ(read.other, 4);
  EXPECT_EQ(read_config(json::parse("{}"), "counted", Counted{5, 6}).count, 5);  // the given config's values stay
  try {
    read_config<Counted>(json::parse(R"({"other": 1})"), "counted");
    FAIL() << "no ConfigError";
  } catch (const ConfigError& error) {
    EXPECT_TRUE(contains(error.what(), "unknown config field counted.other")) << error.what();
  }
}

TEST(ConfigError, IsAnInvalidArgument) {
  EXPECT_THROW(read_settings(json::parse(R"({"count": "x"})")), std::invalid_argument);
}

TEST(ParseJson, ErrorsNameTheSource) {
  try {
    parse_json("{\"a\": ", "settings.json");
    FAIL() << "no ConfigError";
  } catch (const ConfigError& error) {
    EXPECT_TRUE(contains(error.what(), "settings.json: invalid JSON")) << error.what();
  }
  EXPECT_EQ(parse_json(R"({"a": [1, 2]})", "x")["a"][1], 2);
}

TEST(ReadJsonFile, MissingFileIsNamed) {
  try {
    read_json_file("/nonexistent/pickahead/config.json");
    FAIL() << "no ConfigError";
  } catch (const ConfigError& error) {
    EXPECT_TRUE(contains(error.what(), "/nonexistent/pickahead/config.json")) << error.what();
  }
}

TEST(ReadJsonFile, ReadsAndReportsParseErrorsWithThePath) {
  const std::string good = ::testing::TempDir() + "pickahead_test_config_good.json";
  const std::string bad = ::testing::TempDir() + "pickahead_test_config_bad.json";
  std::ofstream(good) << R"({"camera": {"pixel_density": 2000}})";
  std::ofstream(bad) << R"({"camera": })";
  EXPECT_EQ(read_settings(read_json_file(good)).pixel_density, 2000.0);
  try {
    read_json_file(bad);
    FAIL() << "no ConfigError";
  } catch (const ConfigError& error) {
    EXPECT_TRUE(contains(error.what(), bad)) << error.what();
  }
  std::remove(good.c_str());
  std::remove(bad.c_str());
}

}  // namespace
}  // namespace pickahead
