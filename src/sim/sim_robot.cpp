#include "pickahead/sim/sim_robot.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include "depth_renderer.hpp"
#include "pickahead/robot/gripper.hpp"
#include "pickahead/sim/arranged_scenes.hpp"
#include "scene_xml.hpp"
#include "sim_world.hpp"

namespace pickahead::sim {

namespace {

constexpr double park_x_m = 0.0, park_y_m = 0.6, park_z_m = 0.3;  // out of every camera view
constexpr double finger_squeeze_m = -0.005;  // commanded past closed so the fingers keep squeezing
constexpr double finger_rest_speed_m_per_s = 0.01;  // a closing finger slower than this has stopped
constexpr double resting_check_s = 0.04;  // after the lift: objects slow at both ends of this pause sleep
constexpr int max_wake_rounds = 6;           // rounds of waking sleepers next to moved objects, per action
constexpr double moved_object_m = 0.001;     // an object that moved more than this during an action...
constexpr double wake_gap_m = 0.005;         // ...wakes the sleepers whose bounding spheres come this close
constexpr int settle_check_steps = 10;    // settle() looks at the objects' speeds this often

double yaw_of_quat(const double* q) {
  return std::atan2(2.0 * (q[0] * q[3] + q[1] * q[2]), 1.0 - 2.0 * (q[2] * q[2] + q[3] * q[3]));
}

std::atomic<std::uint64_t> last_scene_id{0};

class SimRobotState final : public RobotState {
 public:
  const SimRobot* robot = nullptr;
  std::uint64_t scene_id = 0;
  WorldSnapshot world;
  std::mt19937_64 rng;
  double robot_time_s = 0.0;
  SimStatistics statistics;
  bool settled_by_last_action = false;
};

class Fnv1a {
 public:
  void add_bytes(const void* bytes, std::size_t size) {
    const auto* p = static_cast<const unsigned char*>(bytes);
    for (std::size_t i = 0; i < size; ++i) hash_ = (hash_ ^ p[i]) * 1099511628211ull;
  }
  template <class T>
  void add(const T& value) {
    add_bytes(&value, sizeof value);
  }
  template <class T>
  void add_all(const std::vector<T>& values) {
    add(values.size());
    add_bytes(values.data(), values.size() * sizeof(T));
  }
  std::uint64_t value() const { return hash_; }

 private:
  std::uint64_t hash_ = 14695981039346656037ull;
};

std::uint64_t hash_of(const SimRobotState& s) {
  Fnv1a h;
  h.add_all(s.world.numbers);
  for (const mjWarningStat& w : s.world.warnings) {
    h.add(w.lastinfo);
    h.add(w.number);
  }
  h.add_all(s.world.sleep_qpos);
  h.add_all(s.world.reported_lost);
  std::ostringstream rng_state;
  rng_state << s.rng;
  const std::string rng_text = rng_state.str();
  h.add_bytes(rng_text.data(), rng_text.size());
  h.add(s.robot_time_s);
  h.add(s.statistics.physics_resets);
  h.add(s.statistics.objects_lost);
  h.add(s.statistics.refused_actions);
  h.add(s.statistics.physics_steps);
  h.add(s.settled_by_last_action);
  return h.value();
}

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

// ---------------------------------------------------------------------------------------------------
// Saved states

std::shared_ptr<const RobotState> SimRobot::save_state() const {
  auto state = std::make_shared<SimRobotState>();
  state->robot = this;
  state->scene_id = world_->scene_id;
  state->world = world_->snapshot();
  state->rng = rng_;
  state->robot_time_s = robot_time_s_;
  state->statistics = statistics_;
  state->settled_by_last_action = settled_by_last_action_;
  return state;
}

void SimRobot::restore_state(const RobotState& state) {
  const auto* s = dynamic_cast<const SimRobotState*>(&state);
  if (s == nullptr) throw std::invalid_argument("SimRobot::restore_state: the state is not of a SimRobot");
  if (s->robot != this) {
    throw std::invalid_argument("SimRobot::restore_state: the state is of another SimRobot (scene " +
                                std::to_string(s->scene_id) + "), not of this one (scene " +
                                std::to_string(world_->scene_id) + ")");
  }
  if (s->scene_id != world_->scene_id) {
    throw std::invalid_argument("SimRobot::restore_state: the state is of scene " + std::to_string(s->scene_id) +
                                " of this robot, whose objects have been replaced since (scene " +
                                std::to_string(world_->scene_id) + " now)");
  }
  world_->restore(s->world);
  rng_ = s->rng;
  robot_time_s_ = s->robot_time_s;
  statistics_ = s->statistics;
  settled_by_last_action_ = s->settled_by_last_action;
}

std::uint64_t SimRobot::state_hash() const {
  return hash_of(static_cast<const SimRobotState&>(*save_state()));
}

// ---------------------------------------------------------------------------------------------------
// Objects

void SimRobot::drop_objects(int bin_index, ObjectSet set, int count) {
  const BinGeometry b = bin(bin_index);
  std::vector<ObjectSpec> objects;
  double volume = 0.0;
  for (int i = 0; i < count; ++i) {
    objects.push_back(random_object(set, rng_));
    volume += objects.back().bounding_box_volume_m3;
  }
  const double capacity = config_.scene.max_fill_fraction * b.inner_size_x_m * b.inner_size_y_m * b.wall_height_m;
  if (volume > capacity) {
    throw std::invalid_argument("the bin cannot hold " + std::to_string(count) + " objects of set '" + to_string(set) +
                                "': their bounding boxes take " + std::to_string(volume * 1e6) + " cm^3, more than " +
                                std::to_string(config_.scene.max_fill_fraction) + " of the bin's inner volume (" +
                                std::to_string(capacity * 1e6) + " cm^3 allowed)");
  }
  for (const auto& o : objects) {
    if (2 * o.bounding_radius_m > std::min(b.inner_size_x_m, b.inner_size_y_m)) {
      throw std::invalid_argument("object of family '" + o.family + "' does not fit into the bin");
    }
  }
  rebuild(objects);
  auto& w = *world_;

  // Non-overlapping bounding spheres in a column above the bin, lowest first; then they fall and settle.
  struct Sphere {
    double x, y, z, r;
  };
  std::vector<Sphere> placed;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  double layer_z = 0.0;
  for (int i = 0; i < count; ++i) {
    const double r = objects[static_cast<std::size_t>(i)].bounding_radius_m;
    bool done = false;
    for (int attempt = 0; !done; ++attempt) {
      if (attempt > 0 && attempt % 60 == 0) layer_z += 0.01;
      if (layer_z > 2.0) throw std::invalid_argument("cannot place " + std::to_string(count) + " objects above the bin");
      const double x = b.center_x_m + (unit(rng_) - 0.5) * (b.inner_size_x_m - 2 * r);
      const double y = b.center_y_m + (unit(rng_) - 0.5) * (b.inner_size_y_m - 2 * r);
      const double z = std::max(layer_z, 0.0) + r + 0.003;
      done = std::all_of(placed.begin(), placed.end(), [&](const Sphere& s) {
        return std::hypot(x - s.x, y - s.y, z - s.z) > r + s.r + 0.002;
      });
      if (done) placed.push_back({x, y, z, r});
    }
    double* q = w.data->qpos + w.object_qpos[static_cast<std::size_t>(i)];
    q[0] = placed.back().x;
    q[1] = placed.back().y;
    q[2] = placed.back().z;
    double quat[4] = {normal(rng_), normal(rng_), normal(rng_), normal(rng_)};
    mju_normalize4(quat);
    std::copy(quat, quat + 4, q + 3);
  }
  mj_forward(w.model, w.data);
  settle();
  // Once more with everything awake: in a falling pile some objects come to rest on others that are
  // still sliding, and would stay frozen where those left them.
  w.wake_all();
  settle();
  for (int round = 0; round < 3 && reset_lost_objects(bin_index) > 0; ++round) settle();
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const double* p = w.data->xpos + 3 * w.object_body[i];
    if (!b.contains_xy(p[0], p[1], -b.wall_thickness_m)) {
      throw std::runtime_error("objects do not settle inside bin " + std::to_string(bin_index));
    }
  }
}

void SimRobot::place_objects(int bin_index, const std::vector<Placement>& placements) {
  const BinGeometry b = bin(bin_index);
  for (const auto& p : placements) {
    if (!b.contains_xy(p.x, p.y)) {
      throw std::invalid_argument("placement (" + std::to_string(p.x) + ", " + std::to_string(p.y) +
                                  ") is outside bin " + std::to_string(bin_index));
    }
  }
  place_objects(placements);
}

void SimRobot::place_objects(const std::vector<Placement>& placements) {
  const auto bins = bin_layout(config_.scene);
  for (const auto& p : placements) {
    if (std::none_of(bins.begin(), bins.end(), [&](const BinGeometry& b) { return b.contains_xy(p.x, p.y); })) {
      throw std::invalid_argument("placement (" + std::to_string(p.x) + ", " + std::to_string(p.y) +
                                  ") is in no bin");
    }
  }
  std::vector<ObjectSpec> objects;
  for (const auto& p : placements) objects.push_back(p.object);
  rebuild(objects);
  auto& w = *world_;
  for (std::size_t i = 0; i < placements.size(); ++i) {
    const auto& p = placements[i];
    double* q = w.data->qpos + w.object_qpos[i];
    q[0] = p.x;
    q[1] = p.y;
    q[2] = 1.0;  // measured below
    q[3] = std::cos(p.yaw / 2);
    q[4] = q[5] = 0;
    q[6] = std::sin(p.yaw / 2);
  }
  mj_forward(w.model, w.data);
  // Rest each object on the floor: lift it by the distance from its origin to its lowest point.
  for (std::size_t i = 0; i < placements.size(); ++i) {
    double lowest = 1e9;
    for (int g = 0; g < w.model->ngeom; ++g) {
      if (w.model->geom_bodyid[g] != w.object_body[i]) continue;
      const double* mat = w.data->geom_xmat + 9 * g;
      double bottom = w.data->geom_xpos[3 * g + 2] - geom_half_extent(w.model, g, mat, 2);
      if (w.model->geom_type[g] == mjGEOM_MESH) {
        const int mesh = w.model->geom_dataid[g];
        const float* vert = w.model->mesh_vert + 3 * w.model->mesh_vertadr[mesh];
        bottom = 1e9;
        for (int v = 0; v < w.model->mesh_vertnum[mesh]; ++v) {
          const double z = w.data->geom_xpos[3 * g + 2] + mat[6] * vert[3 * v] + mat[7] * vert[3 * v + 1] +
                           mat[8] * vert[3 * v + 2];
          bottom = std::min(bottom, z);
        }
      }
      lowest = std::min(lowest, bottom);
    }
    w.data->qpos[w.object_qpos[i] + 2] += -lowest + 0.0005;
  }
  mj_forward(w.model, w.data);
  settle();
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

std::vector<unsigned char> SimRobot::model_bytes() const {
  const mjModel* model = world_->model;
  std::vector<unsigned char> bytes(static_cast<std::size_t>(mj_sizeModel(model)));
  mj_saveModel(model, nullptr, bytes.data(), static_cast<int>(bytes.size()));
  return bytes;
}

// ---------------------------------------------------------------------------------------------------
// Camera

OrthographicImage SimRobot::camera_geometry(int bin_index) const {
  const BinGeometry b = bin(bin_index);
  const auto& c = config_.camera;
  const int width = static_cast<int>(std::lround((b.inner_size_x_m + 2 * c.margin_m) * c.pixel_density_px_per_m));
  const int height = static_cast<int>(std::lround((b.inner_size_y_m + 2 * c.margin_m) * c.pixel_density_px_per_m));
  return OrthographicImage(width, height, c.pixel_density_px_per_m, c.depth_min_m, c.depth_max_m,
                           {b.center_x_m, b.center_y_m, c.height_above_floor_m, 0.0});
}

OrthographicImage SimRobot::render_depth(int bin_index, bool sensor_model) {
  const auto& c = config_.camera;
  auto& w = *world_;
  OrthographicImage image = render_view(w.model, w.data, camera_geometry(bin_index), w.camera_groups).depth;
  const int width = image.width(), height = image.height();
  if (sensor_model) {
    // Stereo cameras lose pixels at steep depth edges and add noise elsewhere.
    std::normal_distribution<float> noise(0.0f, static_cast<float>(c.depth_noise_m));
    std::bernoulli_distribution missing(c.edge_missing_probability);
    const auto clean = image.data();
    for (int v = 0; v < height; ++v) {
      for (int u = 0; u < width; ++u) {
        const float d = clean[static_cast<std::size_t>(v) * width + u];
        float jump = 0.0f;
        if (u > 0) jump = std::max(jump, std::abs(d - clean[static_cast<std::size_t>(v) * width + u - 1]));
        if (u + 1 < width) jump = std::max(jump, std::abs(d - clean[static_cast<std::size_t>(v) * width + u + 1]));
        if (v > 0) jump = std::max(jump, std::abs(d - clean[static_cast<std::size_t>(v - 1) * width + u]));
        if (v + 1 < height) jump = std::max(jump, std::abs(d - clean[static_cast<std::size_t>(v + 1) * width + u]));
        float& out = image.at(u, v);
        out = (jump > c.edge_threshold_m && missing(rng_)) ? 0.0f : d + noise(rng_);
      }
    }
  }
  // Outside the camera's range there is no measurement.
  for (float& d : image.data()) {
    if (d != 0.0f && (d < c.depth_min_m || d > c.depth_max_m)) d = 0.0f;
  }
  return image;
}

OrthographicImage SimRobot::take_image(int bin_index) {
  if (!settled_by_last_action_) settle();
  settled_by_last_action_ = false;
  robot_time_s_ += config_.time.image_s;
  return render_depth(bin_index, config_.camera.sensor_model);
}

RgbImage SimRobot::take_color_image(int bin_index) {
  auto& w = *world_;
  return shade(w.model, render_view(w.model, w.data, camera_geometry(bin_index), w.camera_groups));
}

// ---------------------------------------------------------------------------------------------------
// Actions

Outcome SimRobot::execute(const Action& action) {
  if (action.bin < 0 || action.bin >= bin_count()) {
    throw std::invalid_argument("action for bin " + std::to_string(action.bin) + " at " + describe(action.pose) +
                                ": no such bin");
  }
  if (!std::isfinite(action.pose.x + action.pose.y + action.pose.z + action.pose.a)) {
    throw std::invalid_argument("action pose is not finite: " + describe(action.pose));
  }
  Outcome outcome;
  if (fingers_hit_wall(action, bin(action.bin))) {
    ++statistics_.refused_actions;
    outcome.refused_collision = true;
    return outcome;
  }
  auto& w = *world_;
  w.save();
  {
    std::vector<std::array<double, 2>> centers = {{action.pose.x, action.pose.y}};
    if (is_grasp(action.primitive)) {  // where a grasped object will be dropped
      centers.push_back(drop_point(bin(action.bin), bin((action.bin + 1) % bin_count()), action.pose.x, action.pose.y));
    }
    w.sleep_far_from(centers, config_.physics.awake_radius_m, config_.physics.settle_speed_m_per_s);
  }
  const int lost_before = statistics_.objects_lost;
  const std::vector<double> start_positions = w.object_positions();
  std::vector<char> carried;  // objects in the acting bin when a held grasp set off for the other one
  try {
    outcome = is_grasp(action.primitive) ? execute_grasp(action, carried) : execute_shift(action);
  } catch (const BlowUp&) {
    w.restore();
    ++statistics_.physics_resets;
    outcome = Outcome{};
    outcome.physics_reset = true;
  }
  if (!outcome.physics_reset) {
    // The gripper is parked kinematically: first let whatever still touches it come free, or that jump
    // would fling it.
    Stepper stepper(w, config_.physics, statistics_.physics_steps);
    try {
      for (int s = 0; s < static_cast<int>(0.1 / w.model->opt.timestep) && w.gripper_touches_anything(); ++s) {
        stepper.once();
      }
    } catch (const BlowUp&) {
      w.restore();
      ++statistics_.physics_resets;
      outcome = Outcome{};
      outcome.physics_reset = true;
    }
  }
  w.teleport_gripper(park_x_m, park_y_m, park_z_m, 0.0, GripperGeometry::max_opening_m / 2);
  reset_lost_objects(action.bin);
  // Picks count objects at rest, so the settle that the next image needs happens here; take_image does
  // not repeat it (the physics is the same as settling there). It costs no robot time.
  bool settled = settle();
  // Sleepers next to what the action moved may have been frozen leaning on it or while tipping over:
  // wake them and settle again, until nothing next to a sleeper moved in the last settle.
  std::vector<double> reference = start_positions;
  for (int round = 0; settled && round < max_wake_rounds; ++round) {
    if (w.wake_sleepers_near_moved(reference, moved_object_m, wake_gap_m) == 0) break;
    reference = w.object_positions();
    settled = settle();
  }
  settled_by_last_action_ = true;
  if (!outcome.physics_reset && settled && !carried.empty()) {
    const int target_bin = (action.bin + 1) % bin_count();
    outcome.objects_moved_to_other_bin = w.count_staying_inside(carried, bin(target_bin));
  }
  // What left the bins while settling is reported with this action (the next one puts it back).
  report_lost_objects();
  outcome.objects_lost = statistics_.objects_lost - lost_before;
  outcome.robot_time_s = config_.time.cost_of(action.primitive);
  robot_time_s_ += outcome.robot_time_s;
  return outcome;
}


Outcome SimRobot::execute_grasp(const Action& action, std::vector<char>& carried) {
  auto& w = *world_;
  const auto& physics = config_.physics;
  Stepper stepper(w, physics, statistics_.physics_steps);
  const double half_opening = pre_shaped_opening_m(action.primitive) / 2;
  const auto& pose = action.pose;

  double z = pose.z + physics.approach_clearance_m;
  for (;; z += 0.01) {
    w.teleport_gripper(pose.x, pose.y, z, pose.a, half_opening);
    if (!w.gripper_touches_anything() || z > physics.lift_height_m) break;
  }
  const int xyz_act[3] = {w.act_xyz_a[0], w.act_xyz_a[1], w.act_xyz_a[2]};
  const int xyz_qpos[3] = {w.gripper_qpos[0], w.gripper_qpos[1], w.gripper_qpos[2]};
  const double down[3] = {pose.x, pose.y, pose.z};
  stepper.move(xyz_act, xyz_qpos, down, 3, physics.descend_speed_m_per_s);

  // Close until each finger has stopped. (Their sum is no test: squeezing an object, both fingers creep
  // into the soft contacts at about 5.6 mm/s each, which kept a grasp waiting the whole 0.2 s.)
  for (int k = 0; k < 2; ++k) w.data->ctrl[w.act_finger[k]] = finger_squeeze_m;
  stepper.run(0.02);
  for (int s = 0; s < static_cast<int>(0.2 / w.model->opt.timestep); ++s) {
    if (std::max(std::abs(w.data->qvel[w.finger_dof[0]]), std::abs(w.data->qvel[w.finger_dof[1]])) < finger_rest_speed_m_per_s) {
      break;
    }
    stepper.once();
  }

  // Lift; the opening is read once the arm has come to rest above the bin, as on the real robot.
  const double up[3] = {pose.x, pose.y, physics.lift_height_m};
  stepper.move_smoothly(xyz_act, xyz_qpos, up, 3, physics.lift_speed_m_per_s, physics.held_acceleration_m_per_s2, 0.004);
  stepper.run(0.01);
  stepper.sleep_resting_objects_in(resting_check_s);

  Outcome outcome;
  outcome.final_opening_m = w.opening();
  // The robot decides by the finger opening, as the real one does.
  const bool held = outcome.final_opening_m > physics.grasp_detect_opening_m;
  outcome.reward = held ? 1.0 : 0.0;
  if (!held) return outcome;

  // Carry to the same place relative to the other bin, and release.
  const BinGeometry from = bin(action.bin), to = bin((action.bin + 1) % bin_count());
  const std::vector<ObjectState> before = objects();
  carried.assign(before.size(), 0);
  for (std::size_t i = 0; i < before.size(); ++i) carried[i] = before[i].bin == action.bin ? 1 : 0;
  const auto drop = drop_point(from, to, pose.x, pose.y);
  const double carry[3] = {drop[0], drop[1], physics.lift_height_m};
  // Release once the arm is within 2 mm of the drop point: an object let go at speed flies out of the bin.
  // The carry is jerk-limited, as a real arm's motion is: it arrives at rest.
  stepper.move_smoothly(xyz_act, xyz_qpos, carry, 3, physics.carry_speed_m_per_s, physics.held_acceleration_m_per_s2,
                        0.002, 0.1);
  for (int k = 0; k < 2; ++k) w.data->ctrl[w.act_finger[k]] = GripperGeometry::max_opening_m / 2;
  stepper.run(0.02);
  return outcome;
}

Outcome SimRobot::execute_shift(const Action& action) {
  auto& w = *world_;
  const auto& physics = config_.physics;
  Stepper stepper(w, physics, statistics_.physics_steps);
  const auto& pose = action.pose;
  double z = pose.z + physics.approach_clearance_m;
  for (;; z += 0.01) {
    w.teleport_gripper(pose.x, pose.y, z, pose.a, 0.0);
    if (!w.gripper_touches_anything() || z > physics.lift_height_m) break;
  }
  for (int k = 0; k < 2; ++k) w.data->ctrl[w.act_finger[k]] = finger_squeeze_m;
  const int xyz_act[3] = {w.act_xyz_a[0], w.act_xyz_a[1], w.act_xyz_a[2]};
  const int xyz_qpos[3] = {w.gripper_qpos[0], w.gripper_qpos[1], w.gripper_qpos[2]};
  const double down[3] = {pose.x, pose.y, pose.z};
  stepper.move(xyz_act, xyz_qpos, down, 3, physics.descend_speed_m_per_s);
  const double c = std::cos(pose.a), s = std::sin(pose.a);
  const double dx = action.primitive == Primitive::shift_x ? c : -s;
  const double dy = action.primitive == Primitive::shift_x ? s : c;
  const double end[3] = {pose.x + shift_distance_m * dx, pose.y + shift_distance_m * dy, pose.z};
  stepper.move(xyz_act, xyz_qpos, end, 3, physics.shift_speed_m_per_s);
  const double up[3] = {end[0], end[1], pose.z + 0.04};
  stepper.move(xyz_act, xyz_qpos, up, 3, physics.lift_speed_m_per_s);
  Outcome outcome;
  outcome.final_opening_m = w.opening();
  return outcome;
}

}  // namespace pickahead::sim
