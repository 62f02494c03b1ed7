#include "pickahead/sim/sim_robot.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <stdexcept>
#include <string>

#include "pickahead/robot/gripper.hpp"
#include "pickahead/sim/arranged_scenes.hpp"
#include "scene_xml.hpp"
#include "sim_robot_motion.hpp"
#include "sim_world.hpp"
#include "stepper.hpp"

namespace pickahead::sim {

namespace {

constexpr int settle_check_steps = 10;    // settle() looks at the objects' speeds this often

double yaw_of_quat(const double* q) {
  return std::atan2(2.0 * (q[0] * q[3] + q[1] * q[2]), 1.0 - 2.0 * (q[2] * q[2] + q[3] * q[3]));
}

std::atomic<std::uint64_t> last_scene_id{0};

}  // namespace

SimRobot::SimRobot(const SimConfig& config) : config_(config), rng_(config.seed) {
  config_.validate();
  if (config_.scene.object_set == row3_scene_name) {
    config_.scene.object_count = row3_cube_count;  // the scene's own count (the configured one is ignored)
    place_objects(0, row3_placements(bin(0), rng_));
  } else {
    drop_objects(0, object_set_from_string(config_.scene.object_set), config_.scene.object_count);
  }
  statistics_ = {};
}

SimRobot::~SimRobot() = default;

int SimRobot::bin_count() const { return config_.scene.bin_count; }

BinGeometry SimRobot::bin(int index) const {
  if (index < 0 || index >= bin_count()) {
    throw std::out_of_range("bin " + std::to_string(index) + " does not exist (bins 0.." +
                            std::to_string(bin_count() - 1) + ")");
  }
  return bin_layout(config_.scene)[static_cast<std::size_t>(index)];
}

void SimRobot::rebuild(const std::vector<ObjectSpec>& objects) {
  auto world = std::make_unique<World>();
  world->model = load_model_from_string(scene_xml(config_, objects));
  world->data = mj_makeData(world->model);
  world->objects = objects;
  world->scene_id = ++last_scene_id;
  auto& w = *world;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const int body = mj_name2id(w.model, mjOBJ_BODY, ("object" + std::to_string(i)).c_str());
    const int joint = w.model->body_jntadr[body];
    w.object_body.push_back(body);
    w.object_qpos.push_back(w.model->jnt_qposadr[joint]);
    w.object_dof.push_back(w.model->jnt_dofadr[joint]);
  }
  const char* gripper_joints[4] = {"gx", "gy", "gz", "ga"};
  const char* gripper_actuators[4] = {"ax", "ay", "az", "aa"};
  for (int k = 0; k < 4; ++k) {
    const int j = w.joint(gripper_joints[k]);
    w.gripper_qpos[k] = w.model->jnt_qposadr[j];
    w.gripper_dof[k] = w.model->jnt_dofadr[j];
    w.act_xyz_a[k] = w.actuator(gripper_actuators[k]);
  }
  const char* finger_joints[2] = {"fl", "fr"};
  const char* finger_actuators[2] = {"afl", "afr"};
  for (int k = 0; k < 2; ++k) {
    const int j = w.joint(finger_joints[k]);
    w.finger_qpos[k] = w.model->jnt_qposadr[j];
    w.finger_dof[k] = w.model->jnt_dofadr[j];
    w.act_finger[k] = w.actuator(finger_actuators[k]);
  }
  if (w.model->nuserdata != w.model->nbody) {
    throw std::logic_error("the generated scene has no sleep flag per body (scene_body_count is out of date)");
  }
  w.sleep_qpos.assign(7 * objects.size(), 0.0);
  w.reported_lost.assign(objects.size(), 0);
  w.geom_object.assign(static_cast<std::size_t>(w.model->ngeom), -1);
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const int begin = w.model->body_geomadr[w.object_body[i]];
    for (int g = begin; g < begin + w.model->body_geomnum[w.object_body[i]]; ++g) {
      w.geom_object[static_cast<std::size_t>(g)] = static_cast<int>(i);
    }
  }
  w.gripper_body = mj_name2id(w.model, mjOBJ_BODY, "gripper");
  w.gripper_mass_kg = w.model->body_subtreemass[w.gripper_body];
  w.camera_groups = {true, true, false, false, false, false};
  world_ = std::move(world);
  world_->teleport_gripper(park_x_m, park_y_m, park_z_m, 0.0, GripperGeometry::max_opening_m / 2);
  settled_by_last_action_ = false;
}

double SimRobot::settle_all_awake() {
  auto& w = *world_;
  const std::vector<ObjectState> before = objects();
  const std::vector<char> slept = w.sleep_flags();
  w.wake_all();
  settle();
  settled_by_last_action_ = false;
  const std::vector<ObjectState> after = objects();
  double largest = 0.0;
  for (std::size_t i = 0; i < before.size(); ++i) {
    if (slept[i] == 0) continue;
    largest = std::max(largest, std::hypot(after[i].x - before[i].x, after[i].y - before[i].y, after[i].z - before[i].z));
  }
  return largest;
}

void SimRobot::set_object_velocity(std::size_t index, const std::array<double, 6>& velocity) {
  auto& w = *world_;
  if (index >= w.objects.size()) {
    throw std::out_of_range("set_object_velocity: object " + std::to_string(index) + " of " +
                            std::to_string(w.objects.size()));
  }
  w.set_asleep(index, false);
  std::copy(velocity.begin(), velocity.end(), w.data->qvel + w.object_dof[index]);
  settled_by_last_action_ = false;
}

bool SimRobot::settle() {
  auto& w = *world_;
  Stepper stepper(w, config_.physics, statistics_.physics_steps);
  std::vector<int> slow_checks(w.objects.size(), 0);
  const int max_steps = static_cast<int>(config_.physics.settle_max_s / w.model->opt.timestep);
  // Slow at every check over resting_check_s: at rest, not at the top of a bounce nor beginning to tip
  // over (two checks 0.02 s apart froze rods of novel piles that were still tipping).
  const int checks_at_rest =
      1 + static_cast<int>(std::ceil(resting_check_s / (settle_check_steps * w.model->opt.timestep) - 1e-9));
  w.save();
  try {
    for (int s = 0; s < max_steps; s += settle_check_steps) {
      double fastest = 0.0;
      for (std::size_t i = 0; i < w.objects.size(); ++i) {
        const double speed = w.object_speed(i);
        slow_checks[i] = speed < config_.physics.settle_speed_m_per_s ? slow_checks[i] + 1 : 0;
        if (slow_checks[i] >= checks_at_rest) w.set_asleep(i, true);
        if (!w.is_asleep(i)) fastest = std::max(fastest, speed);
      }
      if (fastest < config_.physics.settle_speed_m_per_s && s > 0) return true;
      for (int i = 0; i < settle_check_steps; ++i) stepper.once();
    }
  } catch (const BlowUp&) {
    w.restore();
    ++statistics_.physics_resets;
    return false;
  }
  return true;
}

int SimRobot::reset_lost_objects(int bin_index) {
  auto& w = *world_;
  const auto bins = bin_layout(config_.scene);
  const BinGeometry& b = bins[static_cast<std::size_t>(bin_index)];
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int reset = 0;
  for (std::size_t i = 0; i < w.objects.size(); ++i) {
    if (!w.object_outside_bins(static_cast<int>(i), bins)) continue;
    w.set_asleep(i, false);
    ++reset;
    if (w.reported_lost[i] == 0) ++statistics_.objects_lost;
    w.reported_lost[i] = 0;
    const double r = w.objects[i].bounding_radius_m;
    double* q = w.data->qpos + w.object_qpos[i];
    q[0] = b.center_x_m + (unit(rng_) - 0.5) * (b.inner_size_x_m - 2 * r);
    q[1] = b.center_y_m + (unit(rng_) - 0.5) * (b.inner_size_y_m - 2 * r);
    q[2] = b.wall_height_m + r + 0.05;  // dropped back from above the walls
    for (int k = 0; k < 6; ++k) w.data->qvel[w.object_dof[i] + k] = 0;
  }
  if (reset > 0) mj_forward(w.model, w.data);
  return reset;
}

void SimRobot::report_lost_objects() {
  auto& w = *world_;
  const auto bins = bin_layout(config_.scene);
  for (std::size_t i = 0; i < w.objects.size(); ++i) {
    if (w.reported_lost[i] != 0 || !w.object_outside_bins(static_cast<int>(i), bins)) continue;
    w.reported_lost[i] = 1;
    ++statistics_.objects_lost;
  }
}

std::vector<ObjectState> SimRobot::objects() const {
  const auto& w = *world_;
  const auto bins = bin_layout(config_.scene);
  std::vector<ObjectState> states;
  for (std::size_t i = 0; i < w.objects.size(); ++i) {
    const double* p = w.data->xpos + 3 * w.object_body[i];
    ObjectState s{w.objects[i].family, p[0], p[1], p[2], yaw_of_quat(w.data->qpos + w.object_qpos[i] + 3), -1};
    for (std::size_t b = 0; b < bins.size(); ++b) {
      if (bins[b].contains_xy(p[0], p[1])) s.bin = static_cast<int>(b);
    }
    states.push_back(s);
  }
  return states;
}

int SimRobot::objects_in_bin(int bin_index) const {
  const auto states = objects();
  return static_cast<int>(std::count_if(states.begin(), states.end(), [&](const auto& s) { return s.bin == bin_index; }));
}

const char* to_string(ActionPhase phase) {
  static const char* const names[action_phase_count] = {"descent", "close", "lift", "carry", "release", "sideways", "retreat", "settle"};
  return names[static_cast<int>(phase)];
}

const ActionTrace& SimRobot::last_action_trace() const { return world_->trace; }

double SimRobot::deepest_penetration_m() const { return world_->deepest_object_penetration(); }

std::vector<unsigned char> SimRobot::model_bytes() const {
  const mjModel* model = world_->model;
  std::vector<unsigned char> bytes(static_cast<std::size_t>(mj_sizeModel(model)));
  mj_saveModel(model, nullptr, bytes.data(), static_cast<int>(bytes.size()));
  return bytes;
}

}  // namespace pickahead::sim
