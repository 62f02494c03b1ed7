// SimRobot's scenes: objects of a set dropped into a bin, or objects placed on its floor.
#include "pickahead/sim/sim_robot.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "depth_renderer.hpp"
#include "scene_xml.hpp"
#include "sim_world.hpp"

namespace pickahead::sim {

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

}  // namespace pickahead::sim
