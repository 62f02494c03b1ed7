// What the simulated robot senses through its contacts: the force on the gripper (a wrist force/torque
// estimate), and for evaluation the penetrations of the contacts and the heights below the fingers.
#include <mujoco/mujoco.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "scene_xml.hpp"
#include "sim_world.hpp"

namespace pickahead::sim {

std::array<double, 3> SimRobot::World::gripper_contact_force() const {
  std::array<double, 3> total{0.0, 0.0, 0.0};
  for (int i = 0; i < data->ncon; ++i) {
    const mjContact& c = data->contact[i];
    const bool gripper1 = model->geom_group[c.geom1] == group_gripper;
    const bool gripper2 = model->geom_group[c.geom2] == group_gripper;
    if (gripper1 == gripper2) continue;  // not the gripper, or finger against palm
    mjtNum local[6];
    mj_contactForce(model, data, i, local);
    // The contact frame's rows are its axes (normal first, from geom1 to geom2); the force acts on geom2
    // along them, on geom1 against them.
    const double sign = gripper2 ? 1.0 : -1.0;
    for (int k = 0; k < 3; ++k) {
      total[static_cast<std::size_t>(k)] +=
          sign * (local[0] * c.frame[k] + local[1] * c.frame[3 + k] + local[2] * c.frame[6 + k]);
    }
  }
  return total;
}

double SimRobot::World::deepest_object_penetration() const {
  double deepest = 0.0;
  for (int i = 0; i < data->ncon; ++i) {
    const mjContact& c = data->contact[i];
    if (model->geom_group[c.geom1] == group_gripper || model->geom_group[c.geom2] == group_gripper) continue;
    deepest = std::max(deepest, -c.dist);
  }
  return deepest;
}

std::vector<std::size_t> SimRobot::World::objects_touching_gripper() const {
  std::vector<char> touching(objects.size(), 0);
  for (int i = 0; i < data->ncon; ++i) {
    const mjContact& c = data->contact[i];
    const int o1 = geom_object[static_cast<std::size_t>(c.geom1)], o2 = geom_object[static_cast<std::size_t>(c.geom2)];
    if (model->geom_group[c.geom1] == group_gripper && o2 >= 0) touching[static_cast<std::size_t>(o2)] = 1;
    if (model->geom_group[c.geom2] == group_gripper && o1 >= 0) touching[static_cast<std::size_t>(o1)] = 1;
  }
  std::vector<std::size_t> indices;
  for (std::size_t i = 0; i < touching.size(); ++i) {
    if (touching[i] != 0) indices.push_back(i);
  }
  return indices;
}

std::pair<double, std::vector<std::array<double, 2>>> SimRobot::World::lowest_point_and_footprint(
    const std::vector<std::size_t>& object_indices) const {
  double lowest = 1e9, x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
  for (const std::size_t i : object_indices) {
    const int body = object_body[i];
    for (int g = model->body_geomadr[body]; g < model->body_geomadr[body] + model->body_geomnum[body]; ++g) {
      const mjtNum* size = model->geom_size + 3 * g;
      const mjtNum* R = data->geom_xmat + 9 * g;  // row-major: row k is world axis k in geom coordinates
      // Half extents along world x, y, z of the geom's box (the box around a round shape).
      mjtNum box[3] = {size[0], size[1], size[2]};
      switch (model->geom_type[g]) {
        case mjGEOM_BOX: break;
        case mjGEOM_SPHERE: box[1] = box[2] = size[0]; break;
        case mjGEOM_CAPSULE: box[1] = size[0]; box[2] = size[1] + size[0]; break;
        case mjGEOM_CYLINDER: box[2] = size[1]; box[1] = size[0]; break;
        default: box[0] = box[1] = box[2] = model->geom_rbound[g]; break;
      }
      double half[3];
      for (int k = 0; k < 3; ++k) {
        half[k] = std::abs(R[3 * k]) * box[0] + std::abs(R[3 * k + 1]) * box[1] + std::abs(R[3 * k + 2]) * box[2];
      }
      const mjtNum* p = data->geom_xpos + 3 * g;
      lowest = std::min(lowest, p[2] - half[2]);
      x0 = std::min(x0, p[0] - half[0]);
      x1 = std::max(x1, p[0] + half[0]);
      y0 = std::min(y0, p[1] - half[1]);
      y1 = std::max(y1, p[1] + half[1]);
    }
  }
  constexpr int grid = 5;
  std::vector<std::array<double, 2>> points;
  for (int a = 0; a < grid; ++a) {
    for (int b = 0; b < grid; ++b) {
      points.push_back({x0 + (x1 - x0) * a / (grid - 1), y0 + (y1 - y0) * b / (grid - 1)});
    }
  }
  return {lowest, points};
}

double SimRobot::World::highest_point_below(const std::vector<std::array<double, 2>>& points,
                                            const std::vector<std::size_t>& ignored_objects) const {
  constexpr double ray_start_z_m = 2.0;  // above everything in the scene
  constexpr double past_hit_m = 1e-6;    // a ray that hit an ignored object goes on from just below it
  mjtByte groups[mjNGROUP] = {};
  groups[group_static] = 1;
  groups[group_objects] = 1;
  const mjtNum down[3] = {0.0, 0.0, -1.0};
  double highest = 0.0;
  for (const auto& p : points) {
    mjtNum start[3] = {p[0], p[1], ray_start_z_m};
    for (;;) {
      int geom = -1;
      const mjtNum distance = mj_ray(model, data, start, down, groups, 1, -1, &geom);
      if (geom < 0) break;
      const int object = geom_object[static_cast<std::size_t>(geom)];
      const bool ignored = object >= 0 && std::find(ignored_objects.begin(), ignored_objects.end(),
                                                    static_cast<std::size_t>(object)) != ignored_objects.end();
      if (!ignored) {
        highest = std::max(highest, start[2] - distance);
        break;
      }
      start[2] -= distance + past_hit_m;
    }
  }
  return highest;
}

}  // namespace pickahead::sim
