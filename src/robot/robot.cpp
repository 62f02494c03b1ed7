#include "pickahead/robot/robot.hpp"

#include <cmath>
#include <stdexcept>

namespace pickahead {

bool BinGeometry::contains_xy(double x, double y, double margin_m) const {
  return std::abs(x - center_x_m) <= inner_size_x_m / 2 - margin_m &&
         std::abs(y - center_y_m) <= inner_size_y_m / 2 - margin_m;
}

const ConfigSchema<RobotTimeModel>& RobotTimeModel::schema() {
  constexpr double max_s = 3600.0;
  static const auto schema = ConfigSchema<RobotTimeModel>()
                                 .field("grasp_s", &RobotTimeModel::grasp_s, 0.0, max_s, "a grasp with placing, t_G")
                                 .field("image_s", &RobotTimeModel::image_s, 0.0, max_s, "an image and the motion, t_I")
                                 .field("shift_s", &RobotTimeModel::shift_s, 0.0, max_s, "a shift, t_S");
  return schema;
}

void RobotTimeModel::read(ConfigReader& reader) { schema().read(reader, *this); }

nlohmann::json RobotTimeModel::to_json() const { return schema().to_json(*this); }

}  // namespace pickahead

namespace pickahead {

void Robot::restore_state(const RobotState& /*state*/) {
  throw std::logic_error("Robot::restore_state: this robot has no saved states (only a simulation has)");
}

}  // namespace pickahead
