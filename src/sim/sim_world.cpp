#include "sim_world.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <tuple>

#include "contact_filter.hpp"
#include "scene_xml.hpp"

namespace pickahead::sim {

namespace {

constexpr double gravity_m_per_s2 = 9.81;

// MuJoCo's callbacks are global, set once before any model exists. Errors become exceptions on the
// calling thread; warnings stay out of MUJOCO_LOG.TXT (blow-ups are detected from mjData's warning
// counters instead); contacts honour the sleep flags of each mjData.
void install_mujoco_handlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = [](const char* message) { throw std::runtime_error(std::string("MuJoCo error: ") + message); };
    mju_user_warning = [](const char*) {};
    mjcb_contactfilter = sleep_aware_contact_filter;
  });
}

// Calls f(array, size) for each mjData array of a WorldSnapshot, in a fixed order.
template <class Data, class F>
void for_each_saved_array(const mjModel* m, Data* d, F&& f) {
  f(d->qpos, m->nq);
  f(d->qvel, m->nv);
  f(d->act, m->na);
  f(d->ctrl, m->nu);
  f(d->qacc_warmstart, m->nv);
  f(d->qfrc_applied, m->nv);
  f(d->xfrc_applied, 6 * m->nbody);
  f(d->mocap_pos, 3 * m->nmocap);
  f(d->mocap_quat, 4 * m->nmocap);
  f(d->userdata, m->nuserdata);
  f(d->xpos, 3 * m->nbody);
  f(d->xquat, 4 * m->nbody);
  f(d->xmat, 9 * m->nbody);
  f(d->geom_xpos, 3 * m->ngeom);
  f(d->geom_xmat, 9 * m->ngeom);
}

}  // namespace

mjModel* load_model_from_string(const std::string& xml) {
  install_mujoco_handlers();
  // MuJoCo 2.2.2 has no mj_loadXMLString: load through a virtual file system (about 2 MB, so on the heap).
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* name = "scene.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(xml.size())) != 0) {
    throw std::runtime_error("MuJoCo: cannot allocate the virtual scene file");
  }
  const int index = mj_findFileVFS(vfs.get(), name);
  std::memcpy(vfs->filedata[index], xml.data(), xml.size());
  char error[1000] = "";
  mjModel* model = mj_loadXML(name, vfs.get(), error, sizeof error);
  mj_deleteVFS(vfs.get());
  if (model == nullptr) throw std::runtime_error(std::string("MuJoCo cannot load the generated scene: ") + error);
  return model;
}

std::array<double, 2> drop_point(const BinGeometry& from, const BinGeometry& to, double x, double y) {
  constexpr double inset_m = 0.04;
  const double hx = to.inner_size_x_m / 2 - inset_m, hy = to.inner_size_y_m / 2 - inset_m;
  return {to.center_x_m + std::clamp(x - from.center_x_m, -hx, hx), to.center_y_m + std::clamp(y - from.center_y_m, -hy, hy)};
}

// ---------------------------------------------------------------------------------------------------
// World

SimRobot::World::~World() {
  if (data != nullptr) mj_deleteData(data);
  // The model is constant while it lives; only MuJoCo's deleter wants it mutable.
  if (model != nullptr) mj_deleteModel(const_cast<mjModel*>(model));
}

int SimRobot::World::joint(const char* name) const {
  const int id = mj_name2id(model, mjOBJ_JOINT, name);
  if (id < 0) throw std::logic_error(std::string("scene has no joint ") + name);
  return id;
}

int SimRobot::World::actuator(const char* name) const {
  const int id = mj_name2id(model, mjOBJ_ACTUATOR, name);
  if (id < 0) throw std::logic_error(std::string("scene has no actuator ") + name);
  return id;
}

void SimRobot::World::save() {
  saved_qpos.assign(data->qpos, data->qpos + model->nq);
  saved_qvel.assign(data->qvel, data->qvel + model->nv);
  saved_ctrl.assign(data->ctrl, data->ctrl + model->nu);
  saved_time = data->time;
  saved_asleep = sleep_flags();
  saved_sleep_qpos = sleep_qpos;
}

void SimRobot::World::restore() {
  std::copy(saved_qpos.begin(), saved_qpos.end(), data->qpos);
  std::copy(saved_qvel.begin(), saved_qvel.end(), data->qvel);
  for (std::size_t i = 0; i < objects.size(); ++i) {
    std::fill(data->qvel + object_dof[i], data->qvel + object_dof[i] + 6, 0.0);
  }
  std::copy(saved_ctrl.begin(), saved_ctrl.end(), data->ctrl);
  data->time = saved_time;
  for (std::size_t i = 0; i < objects.size(); ++i) set_asleep(i, saved_asleep[i] != 0);
  sleep_qpos = saved_sleep_qpos;
  for (auto& w : data->warning) w.number = 0;
  mj_forward(model, data);
  for (auto& w : data->warning) w.number = 0;
}

std::size_t SimRobot::World::saved_number_count() const {
  std::size_t count = 1;  // time
  for_each_saved_array(model, data, [&](const mjtNum*, int n) { count += static_cast<std::size_t>(n); });
  return count;
}

WorldSnapshot SimRobot::World::snapshot() const {
  WorldSnapshot s;
  const mjData* d = data;
  s.numbers.reserve(saved_number_count());
  s.numbers.push_back(d->time);
  for_each_saved_array(model, d, [&](const mjtNum* array, int n) { s.numbers.insert(s.numbers.end(), array, array + n); });
  std::copy(std::begin(d->warning), std::end(d->warning), s.warnings.begin());
  s.sleep_qpos = sleep_qpos;
  s.reported_lost = reported_lost;
  return s;
}

void SimRobot::World::restore(const WorldSnapshot& s) {
  if (s.numbers.size() != saved_number_count() || s.sleep_qpos.size() != sleep_qpos.size() ||
      s.reported_lost.size() != reported_lost.size()) {
    throw std::invalid_argument("world snapshot of " + std::to_string(s.numbers.size()) + " numbers and " +
                                std::to_string(s.reported_lost.size()) + " objects does not fit this scene (" +
                                std::to_string(saved_number_count()) + " numbers, " + std::to_string(reported_lost.size()) +
                                " objects)");
  }
  const mjtNum* next = s.numbers.data();
  data->time = *next++;
  for_each_saved_array(model, data, [&](mjtNum* array, int n) {
    std::copy(next, next + n, array);
    next += n;
  });
  std::copy(s.warnings.begin(), s.warnings.end(), std::begin(data->warning));
  sleep_qpos = s.sleep_qpos;
  reported_lost = s.reported_lost;
}

bool SimRobot::World::is_asleep(std::size_t i) const { return body_asleep(model, data, object_body[i]); }

std::vector<char> SimRobot::World::sleep_flags() const {
  std::vector<char> flags(objects.size(), 0);
  for (std::size_t i = 0; i < objects.size(); ++i) flags[i] = is_asleep(i) ? 1 : 0;
  return flags;
}

void SimRobot::World::set_asleep(std::size_t i, bool sleep) {
  if (is_asleep(i) == sleep) return;
  set_body_asleep(data, object_body[i], sleep);
  if (sleep) {
    std::copy(data->qpos + object_qpos[i], data->qpos + object_qpos[i] + 7, sleep_qpos.begin() + 7 * i);
    std::fill(data->qvel + object_dof[i], data->qvel + object_dof[i] + 6, 0.0);
  }
}

void SimRobot::World::wake_all() {
  for (std::size_t i = 0; i < objects.size(); ++i) set_asleep(i, false);
}

int SimRobot::World::wake_sleepers_near_moved(const std::vector<double>& start_positions, double moved_m,
                                              double gap_m) {
  const std::vector<double> now = object_positions();
  const auto distance = [](const double* a, const double* b) { return std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]); };
  std::vector<std::size_t> moved;
  for (std::size_t j = 0; j < objects.size(); ++j) {
    if (distance(now.data() + 3 * j, start_positions.data() + 3 * j) > moved_m) moved.push_back(j);
  }
  int woken = 0;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    if (!is_asleep(i)) continue;
    for (const std::size_t j : moved) {
      const double reach = objects[i].bounding_radius_m + objects[j].bounding_radius_m + gap_m;
      const double* p = now.data() + 3 * i;
      if (distance(p, now.data() + 3 * j) < reach || distance(p, start_positions.data() + 3 * j) < reach) {
        set_asleep(i, false);
        ++woken;
        break;
      }
    }
  }
  return woken;
}

double SimRobot::World::object_speed(std::size_t i) const {
  const double* v = data->qvel + object_dof[i];
  // Rotation counts by the speed of a point 2 cm from the centre.
  return std::max({std::abs(v[0]), std::abs(v[1]), std::abs(v[2]), 0.02 * std::abs(v[3]), 0.02 * std::abs(v[4]),
                   0.02 * std::abs(v[5])});
}

void SimRobot::World::sleep_far_from(const std::vector<std::array<double, 2>>& centers, double radius,
                                     double rest_speed) {
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const double* p = data->xpos + 3 * object_body[i];
    double nearest = 1e9;
    for (const auto& c : centers) nearest = std::min(nearest, std::hypot(p[0] - c[0], p[1] - c[1]));
    set_asleep(i, nearest > radius + objects[i].bounding_radius_m && object_speed(i) < rest_speed);
  }
}

std::vector<std::uint8_t> SimRobot::World::slow_objects(double rest_speed) const {
  std::vector<std::uint8_t> slow(objects.size(), 0);
  for (std::size_t i = 0; i < objects.size(); ++i) slow[i] = object_speed(i) < rest_speed ? 1 : 0;
  return slow;
}

void SimRobot::World::sleep_all_but_held(double rest_speed, const std::vector<std::uint8_t>& slow_before) {
  std::vector<std::uint8_t> held(objects.size(), 0);
  std::vector<int> frontier;
  const auto hold = [&](int object) {
    if (object < 0 || held[static_cast<std::size_t>(object)] != 0) return;
    held[static_cast<std::size_t>(object)] = 1;
    frontier.push_back(object);
  };
  for (int c = 0; c < data->ncon; ++c) {
    const int g1 = data->contact[c].geom1, g2 = data->contact[c].geom2;
    if (model->geom_group[g1] == group_gripper) hold(geom_object[g2]);
    if (model->geom_group[g2] == group_gripper) hold(geom_object[g1]);
  }
  while (!frontier.empty()) {
    const int carrier = frontier.back();
    frontier.pop_back();
    for (int c = 0; c < data->ncon; ++c) {
      const int o1 = geom_object[data->contact[c].geom1], o2 = geom_object[data->contact[c].geom2];
      if (o1 == carrier) hold(o2);
      if (o2 == carrier) hold(o1);
    }
  }
  for (std::size_t i = 0; i < objects.size(); ++i) {
    if (held[i] == 0 && slow_before[i] != 0 && object_speed(i) < rest_speed) set_asleep(i, true);
  }
}

bool SimRobot::World::step(const PhysicsConfig& physics) {
  data->qfrc_applied[gripper_dof[2]] = gripper_mass_kg * gravity_m_per_s2;
  mj_step(model, data);
  for (std::size_t i = 0; i < objects.size(); ++i) {
    if (!is_asleep(i)) continue;
    std::copy(sleep_qpos.begin() + 7 * i, sleep_qpos.begin() + 7 * i + 7, data->qpos + object_qpos[i]);
    std::fill(data->qvel + object_dof[i], data->qvel + object_dof[i] + 6, 0.0);
  }
  // Wake sleepers touched by the gripper or by a moving object.
  for (int c = 0; c < data->ncon; ++c) {
    const int g1 = data->contact[c].geom1, g2 = data->contact[c].geom2;
    const int o1 = geom_object[g1], o2 = geom_object[g2];
    for (const auto& [sleeper, other_geom, other] : {std::tuple{o1, g2, o2}, std::tuple{o2, g1, o1}}) {
      if (sleeper < 0 || !is_asleep(static_cast<std::size_t>(sleeper))) continue;
      const bool gripper = model->geom_group[other_geom] == group_gripper;
      const bool moving = other >= 0 && !is_asleep(static_cast<std::size_t>(other)) &&
                          object_speed(static_cast<std::size_t>(other)) > physics.settle_speed_m_per_s;
      if (gripper || moving) set_asleep(static_cast<std::size_t>(sleeper), false);
    }
  }
  if (data->warning[mjWARN_BADQACC].number > 0 || data->warning[mjWARN_BADQPOS].number > 0 ||
      data->warning[mjWARN_BADQVEL].number > 0) {
    return false;
  }
  // An object's free joint holds its linear velocity (m/s), then its angular one (rad/s). The gripper's
  // joints are actuated and damped; if it blows up, so do the objects it touches (or MuJoCo warns).
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const double* v = data->qvel + object_dof[i];
    if (!(std::hypot(v[0], v[1], v[2]) < physics.max_object_speed_m_per_s)) return false;
    if (!(std::hypot(v[3], v[4], v[5]) < physics.max_object_angular_speed_rad_per_s)) return false;
  }
  return true;
}

void SimRobot::World::teleport_gripper(double x, double y, double z, double a, double finger_q) {
  const double q[4] = {x, y, z, a};
  for (int k = 0; k < 4; ++k) {
    data->qpos[gripper_qpos[k]] = q[k];
    data->qvel[gripper_dof[k]] = 0;
    data->ctrl[act_xyz_a[k]] = q[k];
  }
  for (int k = 0; k < 2; ++k) {
    data->qpos[finger_qpos[k]] = finger_q;
    data->qvel[finger_dof[k]] = 0;
    data->ctrl[act_finger[k]] = finger_q;
  }
  mj_forward(model, data);
}

bool SimRobot::World::gripper_touches_anything() const {
  for (int i = 0; i < data->ncon; ++i) {
    const auto& c = data->contact[i];
    const bool g1 = model->geom_group[c.geom1] == group_gripper, g2 = model->geom_group[c.geom2] == group_gripper;
    if ((g1 != g2) && c.dist < 0.0) return true;
  }
  return false;
}

bool SimRobot::World::object_outside_bins(int i, const std::vector<BinGeometry>& bins) const {
  const double* p = data->xpos + 3 * object_body[static_cast<std::size_t>(i)];
  if (p[2] < -0.05 || p[2] > 1.0 || !std::isfinite(p[0] + p[1] + p[2])) return true;
  for (const auto& b : bins) {
    if (b.contains_xy(p[0], p[1], -b.wall_thickness_m)) return false;
  }
  return true;
}

std::vector<double> SimRobot::World::object_positions() const {
  std::vector<double> positions;
  positions.reserve(3 * objects.size());
  for (const int body : object_body) positions.insert(positions.end(), data->xpos + 3 * body, data->xpos + 3 * body + 3);
  return positions;
}

int SimRobot::World::count_staying_inside(const std::vector<char>& candidates, const BinGeometry& bin) const {
  // After the settle most objects rest; some still roll or rock (a cylinder, a sphere, an object lying on
  // a sleeper, whose contact velocity stays about 1.4 cm/s while it does not move). Below the wall top
  // and slower than this, none can leave: from 1 cm below the top that takes sqrt(2 g 0.01 m) = 0.44 m/s.
  constexpr double staying_speed_m_per_s = 0.1;
  const std::vector<double> now = object_positions();
  int count = 0;
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    const double* p = now.data() + 3 * i;
    const bool inside = bin.contains_xy(p[0], p[1]) && p[2] < bin.wall_height_m;
    if (candidates[i] != 0 && inside && object_speed(i) < staying_speed_m_per_s) ++count;
  }
  return count;
}

}  // namespace pickahead::sim
