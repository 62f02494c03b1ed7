#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "config_schema_checks.hpp"
#include "pickahead/robot/robot.hpp"

namespace pickahead {
namespace {

TEST(BinGeometry, ContainsTheInnerArea) {
  BinGeometry b;  // 0.172 x 0.281 at the origin
  EXPECT_TRUE(b.contains_xy(0.0, 0.0));
  EXPECT_TRUE(b.contains_xy(0.085, 0.14));
  EXPECT_TRUE(b.contains_xy(-0.085, -0.14));
  EXPECT_TRUE(b.contains_xy(0.086, 0.1405));  // the boundary is inside
  EXPECT_FALSE(b.contains_xy(0.0861, 0.0));
  EXPECT_FALSE(b.contains_xy(-0.0861, 0.0));
  EXPECT_FALSE(b.contains_xy(0.0, 0.1406));
  EXPECT_FALSE(b.contains_xy(0.0, -0.1406));
  EXPECT_FALSE(b.contains_xy(0.2, 0.2));
}

TEST(BinGeometry, FollowsTheCentre) {
  BinGeometry b;
  b.center_x_m = -0.111;
  b.center_y_m = 0.02;
  EXPECT_TRUE(b.contains_xy(-0.111, 0.02));
  EXPECT_TRUE(b.contains_xy(-0.111 - 0.085, 0.02 + 0.14));
  EXPECT_FALSE(b.contains_xy(0.0, 0.0));  // 0.111 from the centre along x
  EXPECT_FALSE(b.contains_xy(-0.111, 0.02 - 0.141));
  EXPECT_TRUE(b.contains_xy(-0.111, 0.02 - 0.14));
}

TEST(BinGeometry, MarginShrinksOrGrowsTheArea) {
  BinGeometry b;
  EXPECT_TRUE(b.contains_xy(0.075, 0.0, 0.01));
  EXPECT_FALSE(b.contains_xy(0.077, 0.0, 0.01));
  EXPECT_FALSE(b.contains_xy(0.0, 0.131, 0.01));
  // A negative margin includes the walls (inner + wall thickness).
  EXPECT_FALSE(b.contains_xy(0.09, 0.0));
  EXPECT_TRUE(b.contains_xy(0.09, 0.0, -b.wall_thickness_m));
  EXPECT_FALSE(b.contains_xy(0.097, 0.0, -b.wall_thickness_m));
  // A margin larger than half the bin leaves nothing.
  EXPECT_FALSE(b.contains_xy(0.0, 0.0, 0.09));
}

TEST(RobotTimeModel, SchemaReadsWhatItWritesAndRefusesOutOfRange) {
  test::expect_consistent_schema(RobotTimeModel::schema(), RobotTimeModel{}, "time");
}

TEST(RobotTimeModel, CostsAndConfig) {
  RobotTimeModel t;
  EXPECT_EQ(t.cost_of(Primitive::grasp_025), t.grasp_s);
  EXPECT_EQ(t.cost_of(Primitive::grasp_086), t.grasp_s);
  EXPECT_EQ(t.cost_of(Primitive::shift_x), t.shift_s);
  EXPECT_EQ(t.cost_of(Primitive::shift_y), t.shift_s);
  const auto j = nlohmann::json::parse(R"({"grasp_s": 1.25, "image_s": 0.5})");
  ConfigReader reader(j, "time");
  t.read(reader);
  reader.reject_unknown_fields();
  EXPECT_EQ(t.grasp_s, 1.25);
  EXPECT_EQ(t.image_s, 0.5);
  EXPECT_EQ(t.shift_s, 4.0);
  const auto bad = nlohmann::json::parse(R"({"shift_s": -1})");
  ConfigReader bad_reader(bad, "time");
  try {
    t.read(bad_reader);
    FAIL() << "no ConfigError";
  } catch (const ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("time.shift_s"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace pickahead
