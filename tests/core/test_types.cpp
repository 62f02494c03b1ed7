#include <gtest/gtest.h>

#include <set>
#include <stdexcept>
#include <string>

#include "pickahead/core/types.hpp"

namespace pickahead {
namespace {

// The message of the std::invalid_argument that `f` throws, or "" when it does not throw one.
template <typename F>
std::string invalid_argument_message(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& error) {
    return error.what();
  }
  return "";
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

TEST(Primitive, IndicesAreStableAndRoundTrip) {
  EXPECT_EQ(index_of(Primitive::grasp_025), 0);
  EXPECT_EQ(index_of(Primitive::grasp_050), 1);
  EXPECT_EQ(index_of(Primitive::grasp_070), 2);
  EXPECT_EQ(index_of(Primitive::grasp_086), 3);
  EXPECT_EQ(index_of(Primitive::shift_x), 4);
  EXPECT_EQ(index_of(Primitive::shift_y), 5);
  for (int i = 0; i < primitive_count; ++i) EXPECT_EQ(index_of(primitive_from_index(i)), i);
}

TEST(Primitive, NamesRoundTripAndAreDistinct) {
  const std::string expected[primitive_count] = {"grasp_025", "grasp_050", "grasp_070",
                                                 "grasp_086", "shift_x",   "shift_y"};
  std::set<std::string> names;
  for (int i = 0; i < primitive_count; ++i) {
    const Primitive p = primitive_from_index(i);
    EXPECT_EQ(std::string(to_string(p)), expected[i]);
    EXPECT_EQ(primitive_from_string(to_string(p)), p);
    names.insert(std::string(to_string(p)));
  }
  EXPECT_EQ(names.size(), static_cast<std::size_t>(primitive_count));
}

TEST(Primitive, BadIndexThrowsNamingTheValue) {
  EXPECT_TRUE(contains(invalid_argument_message([] { primitive_from_index(6); }), "6"));
  EXPECT_TRUE(contains(invalid_argument_message([] { primitive_from_index(-1); }), "-1"));
  EXPECT_TRUE(contains(invalid_argument_message([] { primitive_from_index(1234); }), "1234"));
  EXPECT_EQ(invalid_argument_message([] { primitive_from_index(5); }), "");
}

TEST(Primitive, BadNameThrowsNamingTheValue) {
  EXPECT_TRUE(contains(invalid_argument_message([] { primitive_from_string("grasp_100"); }), "'grasp_100'"));
  EXPECT_TRUE(contains(invalid_argument_message([] { primitive_from_string(""); }), "''"));
  // Names are exact: no case folding, no trimming.
  EXPECT_TRUE(contains(invalid_argument_message([] { primitive_from_string("Shift_X"); }), "Shift_X"));
  EXPECT_TRUE(contains(invalid_argument_message([] { primitive_from_string("shift_x "); }), "shift_x "));
}

TEST(Primitive, GraspsAndShifts) {
  EXPECT_EQ(grasp_primitive_count, 4);
  for (int i = 0; i < primitive_count; ++i) {
    const Primitive p = primitive_from_index(i);
    EXPECT_EQ(is_grasp(p), i < 4) << to_string(p);
    EXPECT_EQ(is_shift(p), i >= 4) << to_string(p);
  }
}

TEST(Primitive, PreShapedOpenings) {
  EXPECT_DOUBLE_EQ(pre_shaped_opening_m(Primitive::grasp_025), 0.025);
  EXPECT_DOUBLE_EQ(pre_shaped_opening_m(Primitive::grasp_050), 0.05);
  EXPECT_DOUBLE_EQ(pre_shaped_opening_m(Primitive::grasp_070), 0.07);
  EXPECT_DOUBLE_EQ(pre_shaped_opening_m(Primitive::grasp_086), 0.086);
  EXPECT_TRUE(contains(invalid_argument_message([] { pre_shaped_opening_m(Primitive::shift_x); }), "shift_x"));
  EXPECT_TRUE(contains(invalid_argument_message([] { pre_shaped_opening_m(Primitive::shift_y); }), "shift_y"));
  EXPECT_DOUBLE_EQ(shift_distance_m, 0.03);
}

TEST(Pose, DescribeShowsAllFourValues) {
  const std::string text = describe(Pose{0.125, -0.25, 0.0105, 1.5});
  EXPECT_TRUE(contains(text, "x=0.1250")) << text;
  EXPECT_TRUE(contains(text, "y=-0.2500")) << text;
  EXPECT_TRUE(contains(text, "z=0.0105")) << text;
  EXPECT_TRUE(contains(text, "a=1.5000")) << text;
}

TEST(Action, Defaults) {
  const Action action;
  EXPECT_EQ(action.primitive, Primitive::grasp_050);
  EXPECT_EQ(action.bin, 0);
  const Outcome outcome;
  EXPECT_EQ(outcome.reward, 0.0);
  EXPECT_FALSE(outcome.refused_collision);
  EXPECT_FALSE(outcome.physics_reset);
  EXPECT_EQ(outcome.robot_time_s, 0.0);
}

}  // namespace
}  // namespace pickahead
