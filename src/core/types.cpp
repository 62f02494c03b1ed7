#include "pickahead/core/types.hpp"

#include <cstdio>
#include <stdexcept>

namespace pickahead {

namespace {
constexpr std::array<std::string_view, primitive_count> primitive_names = {
    "grasp_025", "grasp_050", "grasp_070", "grasp_086", "shift_x", "shift_y"};
}

Primitive primitive_from_index(int index) {
  if (index < 0 || index >= primitive_count) {
    throw std::invalid_argument("primitive index " + std::to_string(index) + " is not in 0.." +
                                std::to_string(primitive_count - 1));
  }
  return static_cast<Primitive>(index);
}

double pre_shaped_opening_m(Primitive grasp) {
  if (!is_grasp(grasp)) {
    throw std::invalid_argument("primitive " + std::string(to_string(grasp)) + " is not a grasp");
  }
  return grasp_opening_m[static_cast<std::size_t>(index_of(grasp))];
}

std::string_view to_string(Primitive p) { return primitive_names[static_cast<std::size_t>(index_of(p))]; }

Primitive primitive_from_string(std::string_view name) {
  for (int i = 0; i < primitive_count; ++i) {
    if (primitive_names[static_cast<std::size_t>(i)] == name) return static_cast<Primitive>(i);
  }
  throw std::invalid_argument("unknown primitive '" + std::string(name) +
                              "' (expected grasp_025, grasp_050, grasp_070, grasp_086, shift_x or shift_y)");
}

std::string describe(const Pose& pose) {
  char buffer[128];
  std::snprintf(buffer, sizeof buffer, "(x=%.4f m, y=%.4f m, z=%.4f m, a=%.4f rad)", pose.x, pose.y, pose.z,
                pose.a);
  return buffer;
}

}  // namespace pickahead
