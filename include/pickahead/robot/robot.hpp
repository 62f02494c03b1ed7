#pragma once
// The seam between pickahead and a robot: a simulated one (sim::SimRobot) or, later, a real arm with a
// wrist camera. Everything above this module sees only `Robot`.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "pickahead/core/config_schema.hpp"
#include "pickahead/core/types.hpp"
#include "pickahead/image/orthographic_image.hpp"

namespace pickahead {

// A bin in the world frame: inner floor centre (x, y) at z = 0, inner size along x and y, wall height.
struct BinGeometry {
  double center_x_m = 0.0;
  double center_y_m = 0.0;
  double inner_size_x_m = 0.172;
  double inner_size_y_m = 0.281;
  double wall_height_m = 0.068;
  double wall_thickness_m = 0.01;

  bool contains_xy(double x, double y, double margin_m = 0.0) const;
};

// Robot time of the paper (IV-B): a grasp with placing costs t_G, an image with the motion to take it
// t_I, a shift t_S. Picks per hour = picked objects / robot time * 3600.
struct RobotTimeModel {
  double grasp_s = 6.5;
  double image_s = 2.5;
  double shift_s = 4.0;

  double cost_of(Primitive p) const { return is_grasp(p) ? grasp_s : shift_s; }
  static const ConfigSchema<RobotTimeModel>& schema();  // every field with its JSON name and range
  void read(ConfigReader& reader);
  nlohmann::json to_json() const;
};

// An opaque saved state of a simulated robot and its world (Robot::save_state).
class RobotState {
 public:
  virtual ~RobotState() = default;
};

class Robot {
 public:
  virtual ~Robot() = default;
  virtual int bin_count() const = 0;
  virtual BinGeometry bin(int index) const = 0;
  // Moves to the bin, takes a depth image of it; costs RobotTimeModel::image_s.
  virtual OrthographicImage take_image(int bin) = 0;
  // Executes an action (pose in the world frame, z = finger tip height). A refused action costs no time.
  virtual Outcome execute(const Action& action) = 0;
  // Robot time used since construction (or the last reset), in seconds.
  virtual double robot_time_s() const = 0;
  virtual const RobotTimeModel& time_model() const = 0;
  // The bin as it is now, free of robot time and sensor noise and without disturbing the run: for judging
  // predictions against the truth in simulation. A real robot has none.
  virtual std::optional<OrthographicImage> ground_truth_image(int /*bin*/) { return std::nullopt; }
  // Simulation only: the whole state (world, robot time, random generator, counters), to try actions and
  // come back to it exactly, e.g. to plan with the simulator as the transition model. A real robot has
  // none: nullptr.
  virtual std::shared_ptr<const RobotState> save_state() const { return nullptr; }
  // Back to a state that save_state() of this robot returned. Throws std::invalid_argument for a state
  // of another robot or scene, std::logic_error on a robot without states.
  virtual void restore_state(const RobotState& state);
};

// Makes the robot of one scene: for the simulation a fresh scene per seed (sim::sim_robot_factory); a
// real robot would ignore the seed and ask for a refilled bin. Experiments and collection get one of
// these, so that they never depend on what the robot is.
struct RobotFactory {
  std::function<std::unique_ptr<Robot>(std::uint64_t scene_seed)> make;
  nlohmann::json description;  // what the robots are, for the metadata of results and datasets
};

}  // namespace pickahead
