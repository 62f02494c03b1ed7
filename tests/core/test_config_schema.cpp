#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "config_schema_checks.hpp"
#include "pickahead/core/config_schema.hpp"

namespace pickahead {
namespace {

using nlohmann::json;

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

enum class Mode { fast, careful };

struct Lens {
  double focal_m = 0.05;
  std::array<int, 2> sizes = {3, 4};
};

struct Settings {
  int count = 2;
  double rate = 1.5;
  std::uint64_t seed = 7;
  bool on = false;
  std::string name = "default";
  Mode mode = Mode::careful;
  Lens lens;
};

const ConfigSchema<Lens>& lens_schema() {
  static const auto schema = ConfigSchema<Lens>()
                                 .field("focal_m", &Lens::focal_m, 0.001, 1.0, "focal length")
                                 .field("size1", [](auto& l) -> auto& { return l.sizes[0]; }, 1, 10, "first size")
                                 .field("size2", [](auto& l) -> auto& { return l.sizes[1]; }, 1, 10, "second size");
  return schema;
}

const NamedValues<Mode>& mode_names() {
  static const NamedValues<Mode> names("mode", {{Mode::fast, "fast"}, {Mode::careful, "careful"}});
  return names;
}

const ConfigSchema<Settings>& schema() {
  static const auto schema =
      ConfigSchema<Settings>()
          .field("count", &Settings::count, 1, 5, "how many")
          .field("rate", &Settings::rate, 0.0, 10.0, "how fast")
          .field("seed", &Settings::seed, 0, std::numeric_limits<std::uint64_t>::max(), "seed")
          .field("on", &Settings::on, "switch")
          .field("name", &Settings::name, "label")
          .choice("mode", &Settings::mode, mode_names(), "how")
          .object("lens", &Settings::lens, lens_schema(), "the lens");
  return schema;
}

std::string config_error(const json& j) {
  try {
    schema().from_json(j, "settings");
  } catch (const ConfigError& error) {
    return error.what();
  }
  return "";
}

TEST(ConfigSchema, WritesEveryFieldWithItsJsonType) {
  const json j = schema().to_json(Settings{});
  EXPECT_EQ(j, json::parse(R"({"count": 2, "rate": 1.5, "seed": 7, "on": false, "name": "default",
                               "mode": "careful", "lens": {"focal_m": 0.05, "size1": 3, "size2": 4}})"));
  EXPECT_TRUE(j.at("count").is_number_integer());
  EXPECT_TRUE(j.at("rate").is_number_float());
  EXPECT_TRUE(j.at("seed").is_number_unsigned());
}

TEST(ConfigSchema, ReadWriteReadRoundTrips) {
  Settings s;
  s.count = 5;
  s.rate = 0.1 + 0.2;  // not exactly representable in short decimal
  s.seed = std::numeric_limits<std::uint64_t>::max();
  s.on = true;
  s.name = "x \"y\"";
  s.mode = Mode::fast;
  s.lens.focal_m = 1.0 / 3.0;
  s.lens.sizes = {10, 1};
  const json written = schema().to_json(s);
  const Settings read = schema().from_json(json::parse(written.dump()), "settings");
  EXPECT_EQ(schema().to_json(read), written);
  EXPECT_EQ(read.rate, s.rate);
  EXPECT_EQ(read.seed, s.seed);
  EXPECT_EQ(read.mode, Mode::fast);
  EXPECT_EQ(read.lens.sizes, s.lens.sizes);
}

TEST(ConfigSchema, AbsentFieldsKeepTheirDefaults) {
  const Settings s = schema().from_json(json::parse(R"({"lens": {"size2": 9}})"), "settings");
  EXPECT_EQ(s.count, 2);
  EXPECT_EQ(s.mode, Mode::careful);
  EXPECT_EQ(s.lens.sizes, (std::array<int, 2>{3, 9}));
  EXPECT_EQ(s.lens.focal_m, 0.05);
}

TEST(ConfigSchema, ErrorsNameTheFieldPath) {
  EXPECT_TRUE(contains(config_error({{"count", 6}}), "settings.count = 6 is outside [1, 5]"));
  EXPECT_TRUE(contains(config_error({{"seed", -1}}), "settings.seed = -1 is outside [0, 18446744073709551615]"));
  EXPECT_TRUE(contains(config_error({{"seed", 1.5}}), "settings.seed must be an integer"));
  EXPECT_TRUE(contains(config_error({{"mode", "slow"}}), "settings.mode = \"slow\" is not one of fast or careful"));
  EXPECT_TRUE(contains(config_error({{"mode", 1}}), "settings.mode must be a string"));
  EXPECT_TRUE(contains(config_error({{"lens", {{"size1", 0}}}}), "settings.lens.size1 = 0 is outside [1, 10]"));
  EXPECT_TRUE(contains(config_error({{"lens", {{"zoom", 2}}}}), "unknown config field settings.lens.zoom"));
  EXPECT_TRUE(contains(config_error({{"cout", 2}}), "unknown config field settings.cout"));
}

TEST(ConfigSchema, CheckRangesRefusesValuesSetInCode) {
  Settings s;
  EXPECT_NO_THROW(schema().check_ranges(s, "settings"));
  s.lens.focal_m = 2.0;
  try {
    schema().check_ranges(s, "settings");
    FAIL() << "no ConfigError";
  } catch (const ConfigError& error) {
    EXPECT_TRUE(contains(error.what(), "settings.lens.focal_m = 2.0 is outside")) << error.what();
  }
}

TEST(ConfigSchema, RangesAndDescriptionsForOtherUsers) {
  EXPECT_EQ(schema().range<int>("count").min, 1);
  EXPECT_EQ(schema().range<int>("count").max, 5);
  EXPECT_EQ(schema().range<double>("rate").max, 10.0);
  EXPECT_EQ(schema().range<int>("lens.size2").max, 10);
  EXPECT_TRUE(schema().range<int>("count").contains(5));
  EXPECT_FALSE(schema().range<double>("rate").contains(std::numeric_limits<double>::quiet_NaN()));
  EXPECT_THROW(schema().range<double>("count"), std::logic_error);  // an int field
  EXPECT_THROW(schema().range<int>("lens.zoom"), std::out_of_range);
  EXPECT_EQ(schema().info("mode").choices, (std::vector<std::string>{"fast", "careful"}));

  const json described = schema().describe();
  ASSERT_EQ(described.size(), 9u);  // nested fields flattened to dotted names
  EXPECT_EQ(described[0], json::parse(R"({"name": "count", "type": "integer", "min": 1, "max": 5, "default": 2,
                                          "comment": "how many"})"));
  EXPECT_EQ(described[5].at("choices"), json::parse(R"(["fast", "careful"])"));
  EXPECT_EQ(described[8].at("name"), "lens.size2");
  EXPECT_EQ(described[8].at("default"), 4);
}

TEST(ConfigSchema, EveryBoundIsAcceptedAndEveryValueOutsideRefused) {
  test::expect_consistent_schema(schema(), Settings{}, "settings");
}

TEST(NamedValues, NamesParseAliasesAndErrorsListTheCanonicalNames) {
  const NamedValues<Mode> names("mode", {{Mode::fast, "fast"}, {Mode::careful, "careful"}}, {{"quick", Mode::fast}});
  EXPECT_EQ(names.name(Mode::careful), "careful");
  EXPECT_EQ(names.parse("fast"), Mode::fast);
  EXPECT_EQ(names.parse("quick"), Mode::fast);
  EXPECT_TRUE(names.contains("quick"));
  EXPECT_FALSE(names.contains("slow"));
  EXPECT_EQ(names.names(), (std::vector<std::string>{"fast", "careful"}));
  EXPECT_EQ(names.accepted_names(), (std::vector<std::string>{"fast", "careful", "quick"}));
  try {
    names.parse("slow");
    FAIL() << "an unknown name was accepted";
  } catch (const std::invalid_argument& error) {
    EXPECT_STREQ(error.what(), "unknown mode \"slow\" (expected fast or careful)");
  }
}

struct Gate {
  double threshold = std::numeric_limits<double>::infinity();
  int low = 1, high = 2;
};

const ConfigSchema<Gate>& gate_schema() {
  static const auto schema = ConfigSchema<Gate>()
                                 .threshold("threshold", &Gate::threshold, 0.0, 10.0, "off unless given")
                                 .field("low", &Gate::low, 0, 10, "low")
                                 .field("high", &Gate::high, 0, 10, "high")
                                 .rule([](const Gate& g, const auto& path) {
                                   if (g.low > g.high) throw ConfigError(path("low") + " is above high");
                                 });
  return schema;
}

TEST(ConfigSchema, ThresholdsAreOffWhenAbsentAndWrittenOnlyWhenFinite) {
  EXPECT_FALSE(gate_schema().to_json(Gate{}).contains("threshold"));
  const Gate read = gate_schema().from_json(json::parse(R"({"threshold": 2.5})"), "gate");
  EXPECT_EQ(read.threshold, 2.5);
  EXPECT_EQ(gate_schema().to_json(read).at("threshold"), 2.5);
  EXPECT_TRUE(std::isinf(gate_schema().from_json(json::object(), "gate").threshold));
  EXPECT_THROW(gate_schema().from_json(json::parse(R"({"threshold": 11})"), "gate"), ConfigError);
  EXPECT_TRUE(gate_schema().describe().at(0).at("optional").get<bool>());
  // Every bound of the threshold (the rule between low and high left out: it refuses some of their bounds).
  static const auto threshold_only =
      ConfigSchema<Gate>().threshold("threshold", &Gate::threshold, 0.0, 10.0, "off unless given");
  Gate finite;
  finite.threshold = 1.0;
  test::expect_consistent_schema(threshold_only, finite, "gate");
}

TEST(ConfigSchema, RulesOverSeveralFieldsRunAfterReadingAndNameTheField) {
  EXPECT_NO_THROW(gate_schema().from_json(json::parse(R"({"low": 2, "high": 2})"), "gate"));
  try {
    gate_schema().from_json(json::parse(R"({"low": 3})"), "gate");
    FAIL() << "low above high was accepted";
  } catch (const ConfigError& error) {
    EXPECT_STREQ(error.what(), "gate.low is above high");
  }
}

TEST(ConfigSchema, ChoicesReadAliasesAndRefuseUnknownNamesNamingThePath) {
  static const NamedValues<Mode> names("mode", {{Mode::fast, "fast"}, {Mode::careful, "careful"}}, {{"quick", Mode::fast}});
  struct Pick {
    Mode mode = Mode::careful;
  };
  static const auto pick = ConfigSchema<Pick>().choice("mode", &Pick::mode, names, "how");
  EXPECT_EQ(pick.from_json(json::parse(R"({"mode": "quick"})"), "p").mode, Mode::fast);
  EXPECT_EQ(pick.to_json(Pick{Mode::fast}).at("mode"), "fast");
  try {
    pick.from_json(json::parse(R"({"mode": "slow"})"), "p");
    FAIL();
  } catch (const ConfigError& error) {
    EXPECT_STREQ(error.what(), "p.mode = \"slow\" is not one of fast or careful");
  }
}

struct Scene {
  std::string objects = "blocks";
  int count = 40;
};

struct Collection {
  std::vector<Scene> scenes;
  std::vector<std::string> datasets = {"first.db"};
  std::optional<int> worker;
};

const ConfigSchema<Collection>& collection_schema() {
  static const auto scene = ConfigSchema<Scene>()
                                .field("objects", &Scene::objects, "object set")
                                .field("count", &Scene::count, 1, 500, "objects");
  static const auto schema = ConfigSchema<Collection>()
                                 .list("scenes", &Collection::scenes, scene, "the scenes")
                                 .list("datasets", &Collection::datasets, "the datasets")
                                 .optional("worker", &Collection::worker, 0, 10, "which worker");
  return schema;
}

std::string collection_error(const std::string& text) {
  try {
    collection_schema().from_json(json::parse(text), "collect");
  } catch (const ConfigError& error) {
    return error.what();
  }
  return "";
}

TEST(ConfigSchema, ListsOfObjectsReadEachElementOverItsDefaultsAndNameTheElement) {
  const Collection read =
      collection_schema().from_json(json::parse(R"({"scenes": [{"objects": "mixed", "count": 25}, {"count": 3}]})"), "c");
  ASSERT_EQ(read.scenes.size(), 2u);
  EXPECT_EQ(read.scenes[0].objects, "mixed");
  EXPECT_EQ(read.scenes[0].count, 25);
  EXPECT_EQ(read.scenes[1].objects, "blocks");
  EXPECT_EQ(read.scenes[1].count, 3);
  EXPECT_EQ(collection_schema().to_json(read).at("scenes"),
            json::parse(R"([{"objects": "mixed", "count": 25}, {"objects": "blocks", "count": 3}])"));
  EXPECT_EQ(collection_error(R"({"scenes": [{"count": 2}, {"count": 0}]})"),
            "collect.scenes[1].count = 0 is outside [1, 500]");
  EXPECT_EQ(collection_error(R"({"scenes": [{"cuont": 2}]})"), "unknown config field collect.scenes[0].cuont");
  EXPECT_EQ(collection_error(R"({"scenes": {"count": 2}})"), R"(collect.scenes must be a list of objects, got {"count":2})");
  EXPECT_NE(collection_error(R"({"scenes": [3]})").find("collect.scenes[0]"), std::string::npos);
}

TEST(ConfigSchema, ListsOfStringsReplaceTheDefaultAndNameAWrongElement) {
  EXPECT_EQ(collection_schema().from_json(json::object(), "c").datasets, std::vector<std::string>{"first.db"});
  EXPECT_EQ(collection_schema().from_json(json::parse(R"({"datasets": ["a", "b"]})"), "c").datasets,
            (std::vector<std::string>{"a", "b"}));
  EXPECT_TRUE(collection_schema().from_json(json::parse(R"({"datasets": []})"), "c").datasets.empty());
  EXPECT_EQ(collection_error(R"({"datasets": ["a", 2]})"), "collect.datasets[1] must be a string, got 2");
  EXPECT_EQ(collection_error(R"({"datasets": "a"})"), R"(collect.datasets must be a list of strings, got "a")");
}

TEST(ConfigSchema, OptionalNumbersAreUnsetWhenAbsentAndWrittenOnlyWhenSet) {
  EXPECT_FALSE(collection_schema().from_json(json::object(), "c").worker.has_value());
  EXPECT_FALSE(collection_schema().to_json(Collection{}).contains("worker"));
  const Collection worker = collection_schema().from_json(json::parse(R"({"worker": 0})"), "c");
  ASSERT_TRUE(worker.worker.has_value());
  EXPECT_EQ(*worker.worker, 0);
  EXPECT_EQ(collection_schema().to_json(worker).at("worker"), 0);
  EXPECT_EQ(collection_error(R"({"worker": 11})"), "collect.worker = 11 is outside [0, 10]");
  test::expect_consistent_schema(collection_schema(), worker, "collect");
}

TEST(ConfigSchema, DescribesAListsElementFieldsAfterIt) {
  const json described = collection_schema().describe();
  ASSERT_EQ(described.size(), 5u);
  EXPECT_EQ(described[0].at("name"), "scenes");
  EXPECT_EQ(described[0].at("type"), "list of objects");
  EXPECT_EQ(described[1].at("name"), "scenes[].objects");
  EXPECT_EQ(described[1].at("default"), "blocks");
  EXPECT_EQ(described[2].at("name"), "scenes[].count");
  EXPECT_EQ(described[2].at("default"), 40);
  EXPECT_EQ(described[3].at("type"), "list of strings");
  EXPECT_EQ(described[3].at("default"), json::parse(R"(["first.db"])"));
  EXPECT_TRUE(described[4].at("optional").get<bool>());
  EXPECT_EQ(collection_schema().range<int>("scenes.count").max, 500);
}

}  // namespace
}  // namespace pickahead
