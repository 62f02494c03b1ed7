#include "pickahead/sim/sim_config.hpp"

#include <stdexcept>

#include "pickahead/core/config_schema.hpp"

namespace pickahead::sim {

const NamedValues<ObjectSet>& object_set_names() {
  static const NamedValues<ObjectSet> names("object set",
                                            {{ObjectSet::blocks, "blocks"}, {ObjectSet::mixed, "mixed"}, {ObjectSet::novel, "novel"}});
  return names;
}

ObjectSet object_set_from_string(const std::string& name) {
  try {
    return object_set_names().parse(name);
  } catch (const std::invalid_argument& error) {
    throw ConfigError(error.what());
  }
}

std::string to_string(ObjectSet set) { return object_set_names().name(set); }

const ConfigSchema<SceneConfig>& SceneConfig::schema() {
  using C = SceneConfig;
  static const auto schema =
      ConfigSchema<C>()
          .field("object_set", &C::object_set, "blocks, mixed or novel (random piles), or the arranged scene row3")
          .field("object_count", &C::object_count, 0, 500, "objects dropped into bin 0 at reset (not row3)")
          .field("bin_count", &C::bin_count, 1, 4, "bins side by side along x")
          .field("bin_inner_size_x_m", &C::bin_inner_size_x_m, 0.05, 1.0, "inner size of a bin along x (m)")
          .field("bin_inner_size_y_m", &C::bin_inner_size_y_m, 0.05, 1.0, "inner size of a bin along y (m)")
          .field("bin_wall_height_m", &C::bin_wall_height_m, 0.01, 0.2, "wall height (m)")
          .field("bin_wall_thickness_m", &C::bin_wall_thickness_m, 0.002, 0.05, "wall thickness (m)")
          .field("bin_gap_m", &C::bin_gap_m, 0.0, 1.0, "free space between neighbouring bins' outer walls (m)")
          .field("max_fill_fraction", &C::max_fill_fraction, 0.01, 1.0,
                 "at most this fraction of a bin's inner volume taken by the objects' bounding boxes");
  return schema;
}

const ConfigSchema<CameraConfig>& CameraConfig::schema() {
  using C = CameraConfig;
  static const auto schema =
      ConfigSchema<C>()
          .field("height_above_floor_m", &C::height_above_floor_m, 0.1, 2.0, "camera above the bin floor (m)")
          .field("depth_min_m", &C::depth_min_m, 0.01, 2.0, "depth of the image's value 0 (m from the camera)")
          .field("depth_max_m", &C::depth_max_m, 0.01, 3.0, "depth of the image's largest value (m)")
          .field("pixel_density_px_per_m", &C::pixel_density_px_per_m, 50.0, 5000.0, "pixels per meter")
          .field("margin_m", &C::margin_m, 0.0, 0.1, "beyond the bin's inner area on each side (m)")
          .field("sensor_model", &C::sensor_model, "stereo sensor model: depth noise, missing pixels at steep edges")
          .field("depth_noise_m", &C::depth_noise_m, 0.0, 0.01, "standard deviation of the depth noise (m)")
          .field("edge_threshold_m", &C::edge_threshold_m, 0.0, 0.1, "neighbour depth jump that counts as a steep edge (m)")
          .field("edge_missing_probability", &C::edge_missing_probability, 0.0, 1.0,
                 "probability that a pixel at a steep edge is missing");
  return schema;
}

const ConfigSchema<PhysicsConfig>& PhysicsConfig::schema() {
  using C = PhysicsConfig;
  static const auto schema =
      ConfigSchema<C>()
          .field("timestep_s", &C::timestep_s, 1e-4, 0.01, "MuJoCo time step (s)")
          .field("cone", &C::cone, "friction cone: elliptic or pyramidal")
          .field("impratio", &C::impratio, 1.0, 100.0, "MuJoCo's frictional-to-normal impedance ratio")
          .field("solver", &C::solver, "Newton, CG or PGS")
          .field("solver_iterations", &C::solver_iterations, 1, 1000, "constraint solver iterations")
          .field("solver_tolerance", &C::solver_tolerance, 0.0, 1.0, "constraint solver tolerance")
          .field("object_friction", &C::object_friction, 0.05, 3.0, "sliding friction of object on object")
          .field("bin_friction", &C::bin_friction, 0.05, 3.0, "sliding friction of objects on the bin's floor and walls")
          .field("finger_friction", &C::finger_friction, 0.05, 3.0, "sliding friction of the fingers on anything")
          .field("max_object_speed_m_per_s", &C::max_object_speed_m_per_s, 1.0, 1000.0,
                 "an object faster than this after a step is a blow-up: the action is undone (m/s)")
          .field("max_object_angular_speed_rad_per_s", &C::max_object_angular_speed_rad_per_s, 1.0, 10000.0,
                 "the same for turning (rad/s)")
          .field("contact_time_constant_s", &C::contact_time_constant_s, 1e-4, 0.1,
                 "objects, floor and walls: MuJoCo's solref time constant (s; at least twice the time step)")
          .field("contact_damping_ratio", &C::contact_damping_ratio, 0.1, 10.0, "solref's damping ratio")
          .field("contact_impedance_min", &C::contact_impedance_min, 0.0001, 0.9999,
                 "solimp: impedance at zero penetration")
          .field("contact_impedance_max", &C::contact_impedance_max, 0.0001, 0.9999,
                 "solimp: impedance at contact_impedance_width_m")
          .field("contact_impedance_width_m", &C::contact_impedance_width_m, 1e-6, 0.01,
                 "solimp: penetration over which the impedance rises (m)")
          .field("approach_clearance_m", &C::approach_clearance_m, 0.001, 0.2,
                 "the guarded descent starts this far above the highest point under the fingers (m)")
          .field("descend_speed_m_per_s", &C::descend_speed_m_per_s, 0.001, 1.0, "guarded descent speed (m/s)")
          .field("grasp_stop_force_n", &C::grasp_stop_force_n, 0.1, 100.0,
                 "a grasp's descent stops above this upward contact force on the gripper (N)")
          .field("shift_stop_force_n", &C::shift_stop_force_n, 0.1, 100.0, "a shift's descent stops above this (N)")
          .field("shift_side_stop_force_n", &C::shift_side_stop_force_n, 0.1, 100.0,
                 "a shift's sideways motion stops above this horizontal contact force (N)")
          .field("shift_speed_m_per_s", &C::shift_speed_m_per_s, 0.01, 5.0, "sideways speed of a shift (m/s)")
          .field("finger_speed_m_per_s", &C::finger_speed_m_per_s, 0.001, 1.0,
                 "the opening closes and opens at this speed (m/s)")
          .field("grasp_force_n", &C::grasp_force_n, 1.0, 200.0, "each finger presses with at most this force (N)")
          .field("grasp_detect_opening_m", &C::grasp_detect_opening_m, 0.0, 0.05,
                 "opening after the lift above which an object is held (m)")
          .field("lift_speed_m_per_s", &C::lift_speed_m_per_s, 0.01, 5.0, "simulated lift speed (m/s)")
          .field("carry_speed_m_per_s", &C::carry_speed_m_per_s, 0.01, 5.0, "simulated carry speed (m/s)")
          .field("held_acceleration_m_per_s2", &C::held_acceleration_m_per_s2, 0.1, 200.0,
                 "the lift's and the carry's acceleration limit with held objects (m/s^2)")
          .field("release_speed_m_per_s", &C::release_speed_m_per_s, 0.001, 1.0,
                 "the fingers open once the gripper and what it holds are slower than this (m/s)")
          .field("release_clearance_m", &C::release_clearance_m, 0.0, 0.5,
                 "held objects are lowered to this far above what lies below them before the release (m)")
          .field("release_wait_max_s", &C::release_wait_max_s, 0.0, 5.0, "waiting for that at most this long (s)")
          .field("lift_height_m", &C::lift_height_m, 0.05, 0.5, "finger tip height after the lift (m)")
          .field("settle_speed_m_per_s", &C::settle_speed_m_per_s, 1e-5, 1.0, "piles count as settled below this speed (m/s)")
          .field("settle_max_s", &C::settle_max_s, 0.0, 10.0, "settling at most this long (s)")
          .field("awake_radius_m", &C::awake_radius_m, 0.0, 10.0,
                 "objects at rest farther than this from the action sleep until touched (m)");
  return schema;
}

const ConfigSchema<SimConfig>& SimConfig::schema() {
  using C = SimConfig;
  static const auto schema = ConfigSchema<C>()
                                 .object("scene", &C::scene, SceneConfig::schema(), "the bins and the objects")
                                 .object("camera", &C::camera, CameraConfig::schema(), "the orthographic depth camera")
                                 .object("physics", &C::physics, PhysicsConfig::schema(), "MuJoCo and the motions")
                                 .object("time", &C::time, RobotTimeModel::schema(), "the robot-time model (paper IV-B)")
                                 .field("seed", &C::seed, 0, 2147483647, "the scene's random seed");
  return schema;
}

SimConfig SimConfig::from_json(const nlohmann::json& json) {
  SimConfig c = schema().from_json(json, "");
  c.validate();
  return c;
}

nlohmann::json SimConfig::to_json() const { return schema().to_json(*this); }

void SimConfig::validate() const {
  try {
    if (scene.object_set != row3_scene_name) object_set_from_string(scene.object_set);
  } catch (const ConfigError& error) {
    throw ConfigError(std::string("scene.object_set: ") + error.what() + ", or the arranged scene " +
                      std::string(row3_scene_name));
  }
  if (!(camera.depth_min_m < camera.depth_max_m)) {
    throw ConfigError("camera.depth_min_m (" + std::to_string(camera.depth_min_m) +
                      ") must be less than camera.depth_max_m (" + std::to_string(camera.depth_max_m) + ")");
  }
  if (camera.height_above_floor_m > camera.depth_max_m) {
    throw ConfigError("camera.height_above_floor_m (" + std::to_string(camera.height_above_floor_m) +
                      ") must be within the depth range, or the bin floor is not measured");
  }
  if (physics.lift_height_m < scene.bin_wall_height_m + 0.03) {
    throw ConfigError("physics.lift_height_m (" + std::to_string(physics.lift_height_m) +
                      ") must clear the bin walls (scene.bin_wall_height_m + 0.03)");
  }
  if (physics.cone != "pyramidal" && physics.cone != "elliptic") {
    throw ConfigError("physics.cone must be \"pyramidal\" or \"elliptic\", got \"" + physics.cone + "\"");
  }
  if (physics.solver != "Newton" && physics.solver != "CG" && physics.solver != "PGS") {
    throw ConfigError("physics.solver must be \"Newton\", \"CG\" or \"PGS\", got \"" + physics.solver + "\"");
  }
  if (scene.object_count < 0) throw ConfigError("scene.object_count must not be negative");
  // MuJoCo would silently raise a shorter one to 2 time steps (mjMINVAL, "refsafe").
  if (physics.contact_time_constant_s < 2 * physics.timestep_s) {
    throw ConfigError("physics.contact_time_constant_s (" + std::to_string(physics.contact_time_constant_s) +
                      ") must be at least twice physics.timestep_s (" + std::to_string(physics.timestep_s) + ")");
  }
}

}  // namespace pickahead::sim
