#include "pickahead/sim/object_sets.hpp"

#include <cmath>
#include <stdexcept>

namespace pickahead::sim {

namespace {

using Rng = std::mt19937_64;

double uniform(Rng& rng, double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); }

// Rotation about z by angle t, as a MuJoCo quaternion (w, x, y, z).
std::array<double, 4> quat_z(double t) { return {std::cos(t / 2), 0, 0, std::sin(t / 2)}; }
// Rotation that turns the geom's z axis (cylinder/capsule axis) onto the body's x axis.
constexpr std::array<double, 4> axis_to_x = {0.70710678118654752, 0, 0.70710678118654752, 0};
// Turns the geom's z axis onto the body's x axis, then about z by t: lying rods in the xy plane.
std::array<double, 4> lying_axis(double t) {
  const auto q1 = quat_z(t);
  const auto& q2 = axis_to_x;
  return {q1[0] * q2[0] - q1[3] * q2[3], q1[0] * q2[1] - q1[3] * q2[2], q1[0] * q2[2] + q1[3] * q2[1],
          q1[0] * q2[3] + q1[3] * q2[0]};
}

GeomSpec box(double hx, double hy, double hz, std::array<double, 3> pos = {}) {
  return {GeomShape::box, {hx, hy, hz}, pos, {1, 0, 0, 0}, {}};
}

// Half extent of a geom along body axis k, from its rotation (quaternion) in the body frame.
double half_extent(const GeomSpec& g, int k) {
  const auto& q = g.quat;
  // Row k of the rotation matrix of q: the body axis k in the geom frame.
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  const double rows[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                             {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                             {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
  const double r0 = std::abs(rows[k][0]), r1 = std::abs(rows[k][1]), r2 = std::abs(rows[k][2]);
  switch (g.shape) {
    case GeomShape::box: return r0 * g.size[0] + r1 * g.size[1] + r2 * g.size[2];
    case GeomShape::sphere: return g.size[0];
    case GeomShape::cylinder: return r2 * g.size[1] + g.size[0] * std::sqrt(std::max(0.0, 1 - r2 * r2));
    case GeomShape::capsule: return r2 * g.size[1] + g.size[0];
    case GeomShape::mesh:
    default: {
      double e = 0.0;
      for (std::size_t i = 0; i + 2 < g.mesh_vertices.size(); i += 3) {
        e = std::max(e, std::abs(rows[k][0] * g.mesh_vertices[i] + rows[k][1] * g.mesh_vertices[i + 1] +
                                 rows[k][2] * g.mesh_vertices[i + 2]));
      }
      return e;
    }
  }
}

// Bounding radius about the body origin and the volume of the body-aligned bounding box.
void finish(ObjectSpec& object, Rng& rng, double density_lo, double density_hi) {
  double radius = 0.0;
  std::array<double, 3> lo{1e9, 1e9, 1e9}, hi{-1e9, -1e9, -1e9};
  for (const auto& g : object.geoms) {
    std::array<double, 3> e{};
    for (int k = 0; k < 3; ++k) {
      e[k] = half_extent(g, k);
      lo[k] = std::min(lo[k], g.pos[k] - e[k]);
      hi[k] = std::max(hi[k], g.pos[k] + e[k]);
    }
    double r = std::hypot(e[0], e[1], e[2]);
    if (g.shape == GeomShape::sphere) r = g.size[0];
    radius = std::max(radius, std::hypot(g.pos[0], g.pos[1], g.pos[2]) + r);
  }
  object.bounding_radius_m = radius;
  object.bounding_box_volume_m3 = (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]);
  object.density_kg_per_m3 = uniform(rng, density_lo, density_hi);
  object.rgba = {uniform(rng, 0.15, 0.95), uniform(rng, 0.15, 0.95), uniform(rng, 0.15, 0.95), 1.0};
}

// Composite shapes: two or more boxes of thickness t (half extent h) meeting without overlap gaps.
ObjectSpec l_shape(Rng& rng) {
  ObjectSpec o{"l_shape", {}, 0, {}, 0, 0};
  const double a = uniform(rng, 0.015, 0.03), b = uniform(rng, 0.012, 0.025), h = uniform(rng, 0.006, 0.01),
               w = uniform(rng, 0.008, 0.015);
  // Long arm along x, short arm along y at the arm's -x end.
  o.geoms.push_back(box(a, h, w));
  o.geoms.push_back(box(h, b, w, {-a + h, b + h, 0}));
  return o;
}

ObjectSpec t_shape(Rng& rng) {
  ObjectSpec o{"t_shape", {}, 0, {}, 0, 0};
  const double a = uniform(rng, 0.015, 0.03), b = uniform(rng, 0.012, 0.025), h = uniform(rng, 0.006, 0.01),
               w = uniform(rng, 0.008, 0.015);
  o.geoms.push_back(box(a, h, w));
  o.geoms.push_back(box(h, b, w, {0, b + h, 0}));
  return o;
}

ObjectSpec u_shape(Rng& rng) {
  ObjectSpec o{"u_shape", {}, 0, {}, 0, 0};
  const double a = uniform(rng, 0.015, 0.03), b = uniform(rng, 0.01, 0.02), h = uniform(rng, 0.005, 0.008),
               w = uniform(rng, 0.008, 0.014);
  o.geoms.push_back(box(a, h, w));
  o.geoms.push_back(box(h, b, w, {-a + h, b + h, 0}));
  o.geoms.push_back(box(h, b, w, {a - h, b + h, 0}));
  return o;
}

ObjectSpec cross(Rng& rng) {
  ObjectSpec o{"cross", {}, 0, {}, 0, 0};
  const double a = uniform(rng, 0.02, 0.035), b = uniform(rng, 0.02, 0.035), h = uniform(rng, 0.005, 0.008),
               w = uniform(rng, 0.006, 0.012);
  o.geoms.push_back(box(a, h, w));
  o.geoms.push_back(box(h, b, w));
  return o;
}

ObjectSpec tripod(Rng& rng) {
  ObjectSpec o{"tripod", {}, 0, {}, 0, 0};
  const double r = uniform(rng, 0.005, 0.008), half = uniform(rng, 0.012, 0.02);
  for (int k = 0; k < 3; ++k) {
    const double t = 2.0 * M_PI * k / 3.0;
    GeomSpec arm{GeomShape::capsule, {r, half, 0}, {(half + r) * std::cos(t), (half + r) * std::sin(t), 0},
                 lying_axis(t), {}};
    o.geoms.push_back(arm);
  }
  return o;
}

ObjectSpec z_shape(Rng& rng) {
  ObjectSpec o{"z_shape", {}, 0, {}, 0, 0};
  const double a = uniform(rng, 0.012, 0.02), b = uniform(rng, 0.012, 0.02), h = uniform(rng, 0.005, 0.008),
               w = uniform(rng, 0.008, 0.012);
  o.geoms.push_back(box(h, b, w));
  o.geoms.push_back(box(a, h, w, {a - h, b + h, 0}));
  o.geoms.push_back(box(a, h, w, {-a + h, -b - h, 0}));
  return o;
}

ObjectSpec convex_mesh(Rng& rng) {
  ObjectSpec o{"convex_mesh", {}, 0, {}, 0, 0};
  GeomSpec g{GeomShape::mesh, {}, {}, {1, 0, 0, 0}, {}};
  const double rx = uniform(rng, 0.012, 0.03), ry = uniform(rng, 0.012, 0.03), rz = uniform(rng, 0.01, 0.02);
  const int points = 14;
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int i = 0; i < points; ++i) {
    const double x = normal(rng), y = normal(rng), z = normal(rng);
    const double n = std::max(1e-9, std::hypot(x, y, z));
    // Points on an ellipsoid surface, pulled in at random: irregular pebbles and faceted stones.
    const double s = uniform(rng, 0.75, 1.0);
    g.mesh_vertices.insert(g.mesh_vertices.end(), {s * rx * x / n, s * ry * y / n, s * rz * z / n});
  }
  o.geoms.push_back(g);
  return o;
}

}  // namespace

const std::vector<std::string>& families_of(ObjectSet set) {
  static const std::vector<std::string> blocks = {"block"};
  static const std::vector<std::string> mixed = {"cube",    "box",     "cylinder", "sphere", "capsule",
                                                 "disc",    "l_shape", "t_shape",  "u_shape"};
  static const std::vector<std::string> novel = {"rod", "cross", "tripod", "z_shape", "convex_mesh"};
  switch (set) {
    case ObjectSet::blocks: return blocks;
    case ObjectSet::mixed: return mixed;
    case ObjectSet::novel:
    default: return novel;
  }
}

ObjectSpec make_object(const std::string& family, Rng& rng) {
  ObjectSpec o{family, {}, 0, {}, 0, 0};
  double density_lo = 300.0, density_hi = 1200.0;
  if (family == "block") {
    // YCB Box and Blocks Test: 2.5 cm wooden cubes.
    o.geoms.push_back(box(0.0125, 0.0125, 0.0125));
    density_lo = 600.0;
    density_hi = 700.0;
  } else if (family == "cube") {
    const double h = uniform(rng, 0.01, 0.02);
    o.geoms.push_back(box(h, h, h));
  } else if (family == "box") {
    o.geoms.push_back(box(uniform(rng, 0.0075, 0.035), uniform(rng, 0.0075, 0.025), uniform(rng, 0.0075, 0.02)));
  } else if (family == "cylinder") {
    o.geoms.push_back({GeomShape::cylinder, {uniform(rng, 0.008, 0.02), uniform(rng, 0.01, 0.03), 0}, {}, {1, 0, 0, 0}, {}});
  } else if (family == "sphere") {
    o.geoms.push_back({GeomShape::sphere, {uniform(rng, 0.01, 0.022), 0, 0}, {}, {1, 0, 0, 0}, {}});
  } else if (family == "capsule") {
    o.geoms.push_back({GeomShape::capsule, {uniform(rng, 0.007, 0.014), uniform(rng, 0.008, 0.02), 0}, {}, {1, 0, 0, 0}, {}});
  } else if (family == "disc") {
    o.geoms.push_back({GeomShape::cylinder, {uniform(rng, 0.015, 0.03), uniform(rng, 0.004, 0.008), 0}, {}, {1, 0, 0, 0}, {}});
  } else if (family == "l_shape") {
    o = l_shape(rng);
  } else if (family == "t_shape") {
    o = t_shape(rng);
  } else if (family == "u_shape") {
    o = u_shape(rng);
  } else if (family == "rod") {
    // Longer than anything in `mixed` (up to 7 cm): 8-12 cm, thin.
    o.geoms.push_back({GeomShape::cylinder, {uniform(rng, 0.004, 0.007), uniform(rng, 0.04, 0.06), 0}, {}, axis_to_x, {}});
  } else if (family == "cross") {
    o = cross(rng);
  } else if (family == "tripod") {
    o = tripod(rng);
  } else if (family == "z_shape") {
    o = z_shape(rng);
  } else if (family == "convex_mesh") {
    o = convex_mesh(rng);
  } else {
    throw std::invalid_argument("unknown object family '" + family + "'");
  }
  o.family = family;
  finish(o, rng, density_lo, density_hi);
  return o;
}

ObjectSpec random_object(ObjectSet set, Rng& rng) {
  const auto& families = families_of(set);
  std::uniform_int_distribution<std::size_t> pick(0, families.size() - 1);
  return make_object(families[pick(rng)], rng);
}

}  // namespace pickahead::sim
