#include "pickahead/sim/sim_config.hpp"

#include <stdexcept>

namespace pickahead::sim {

ObjectSet object_set_from_string(const std::string& name) {
  if (name == "blocks") return ObjectSet::blocks;
  if (name == "mixed") return ObjectSet::mixed;
  if (name == "novel") return ObjectSet::novel;
  throw ConfigError("unknown object set '" + name + "' (expected blocks, mixed or novel)");
}

std::string to_string(ObjectSet set) {
  switch (set) {
    case ObjectSet::blocks: return "blocks";
    case ObjectSet::mixed: return "mixed";
    case ObjectSet::novel:
    default: return "novel";
  }
}

SimConfig SimConfig::from_json(const nlohmann::json& json) {
  SimConfig c;
  ConfigReader root(json, "");
  root.read_object("scene", [&](ConfigReader& r) {
    auto& s = c.scene;
    r.read("object_set", s.object_set);
    r.read("object_count", s.object_count, 0, 500);
    r.read("bin_count", s.bin_count, 1, 4);
    r.read("bin_inner_size_x_m", s.bin_inner_size_x_m, 0.05, 1.0);
    r.read("bin_inner_size_y_m", s.bin_inner_size_y_m, 0.05, 1.0);
    r.read("bin_wall_height_m", s.bin_wall_height_m, 0.01, 0.2);
    r.read("bin_wall_thickness_m", s.bin_wall_thickness_m, 0.002, 0.05);
    r.read("bin_gap_m", s.bin_gap_m, 0.0, 1.0);
    r.read("max_fill_fraction", s.max_fill_fraction, 0.01, 1.0);
  });
  root.read_object("camera", [&](ConfigReader& r) {
    auto& k = c.camera;
    r.read("height_above_floor_m", k.height_above_floor_m, 0.1, 2.0);
    r.read("depth_min_m", k.depth_min_m, 0.01, 2.0);
    r.read("depth_max_m", k.depth_max_m, 0.01, 3.0);
    r.read("pixel_density_px_per_m", k.pixel_density_px_per_m, 50.0, 5000.0);
    r.read("margin_m", k.margin_m, 0.0, 0.1);
    r.read("sensor_model", k.sensor_model);
    r.read("depth_noise_m", k.depth_noise_m, 0.0, 0.01);
    r.read("edge_threshold_m", k.edge_threshold_m, 0.0, 0.1);
    r.read("edge_missing_probability", k.edge_missing_probability, 0.0, 1.0);
  });
  root.read_object("physics", [&](ConfigReader& r) {
    auto& p = c.physics;
    r.read("timestep_s", p.timestep_s, 1e-4, 0.01);
    r.read("cone", p.cone);
    r.read("impratio", p.impratio, 1.0, 100.0);
    r.read("solver", p.solver);
    r.read("solver_iterations", p.solver_iterations, 1, 1000);
    r.read("solver_tolerance", p.solver_tolerance, 0.0, 1.0);
    r.read("object_friction", p.object_friction, 0.05, 3.0);
    r.read("finger_friction", p.finger_friction, 0.05, 3.0);
    r.read("max_object_speed_m_per_s", p.max_object_speed_m_per_s, 1.0, 1000.0);
    r.read("max_object_angular_speed_rad_per_s", p.max_object_angular_speed_rad_per_s, 1.0, 10000.0);
    r.read("descend_speed_m_per_s", p.descend_speed_m_per_s, 0.01, 5.0);
    r.read("lift_speed_m_per_s", p.lift_speed_m_per_s, 0.01, 5.0);
    r.read("carry_speed_m_per_s", p.carry_speed_m_per_s, 0.01, 5.0);
    r.read("held_acceleration_m_per_s2", p.held_acceleration_m_per_s2, 0.1, 200.0);
    r.read("shift_speed_m_per_s", p.shift_speed_m_per_s, 0.01, 5.0);
    r.read("approach_clearance_m", p.approach_clearance_m, 0.0, 0.2);
    r.read("lift_height_m", p.lift_height_m, 0.05, 0.5);
    r.read("grasp_detect_opening_m", p.grasp_detect_opening_m, 0.0, 0.05);
    r.read("settle_speed_m_per_s", p.settle_speed_m_per_s, 1e-5, 1.0);
    r.read("settle_max_s", p.settle_max_s, 0.0, 10.0);
    r.read("awake_radius_m", p.awake_radius_m, 0.0, 10.0);
  });
  root.read_object("time", [&](ConfigReader& r) { c.time.read(r); });
  int seed = 0;
  root.read("seed", seed, 0, 2147483647);
  c.seed = static_cast<std::uint64_t>(seed);
  root.reject_unknown_fields();
  c.validate();
  return c;
}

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
}

}  // namespace pickahead::sim
