#include "pickahead/robot/robot.hpp"

#include <cmath>

namespace pickahead {

bool BinGeometry::contains_xy(double x, double y, double margin_m) const {
  return std::abs(x - center_x_m) <= inner_size_x_m / 2 - margin_m &&
         std::abs(y - center_y_m) <= inner_size_y_m / 2 - margin_m;
}

void RobotTimeModel::read(ConfigReader& reader) {
  reader.read("grasp_s", grasp_s, 0.0, 3600.0);
  reader.read("image_s", image_s, 0.0, 3600.0);
  reader.read("shift_s", shift_s, 0.0, 3600.0);
}

}  // namespace pickahead
