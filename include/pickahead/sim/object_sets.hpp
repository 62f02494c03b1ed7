#pragma once
// The object sets (docs/architecture.md): `blocks` (2.5 cm cubes), `mixed` (the training set) and `novel` (shape
// families that never occur in `mixed`). Each object is a rigid body of one or more primitive geoms.

#include <array>
#include <random>
#include <string>
#include <vector>

#include "pickahead/sim/sim_config.hpp"

namespace pickahead::sim {

enum class GeomShape { box, sphere, cylinder, capsule, mesh };

struct GeomSpec {
  GeomShape shape = GeomShape::box;
  // MuJoCo size convention: box half extents; sphere radius; cylinder/capsule radius, half length.
  std::array<double, 3> size{};
  std::array<double, 3> pos{};             // in the body frame, meters
  std::array<double, 4> quat{1, 0, 0, 0};  // in the body frame (w, x, y, z)
  std::vector<double> mesh_vertices;       // mesh only: x y z triples; MuJoCo takes their convex hull
};

struct ObjectSpec {
  std::string family;  // e.g. "cube", "l_shape", "rod"
  std::vector<GeomSpec> geoms;
  double density_kg_per_m3 = 600.0;
  std::array<double, 4> rgba{0.8, 0.6, 0.4, 1.0};
  double bounding_radius_m = 0.0;     // about the body origin, over all geoms
  double bounding_box_volume_m3 = 0.0;
};

// The shape families of a set, in a fixed order.
const std::vector<std::string>& families_of(ObjectSet set);
// One object of the set, family drawn uniformly, sizes/colour/density randomized (blocks: fixed size).
ObjectSpec random_object(ObjectSet set, std::mt19937_64& rng);
ObjectSpec make_object(const std::string& family, std::mt19937_64& rng);

}  // namespace pickahead::sim
