#include "scene_xml.hpp"

#include <cstdio>
#include <sstream>

#include "contact_filter.hpp"

namespace pickahead::sim {

namespace {

std::string fmt(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.9g", v);
  return buffer;
}

std::string vec(const double* v, int n) {
  std::string s;
  for (int i = 0; i < n; ++i) {
    if (i > 0) s += ' ';
    s += fmt(v[i]);
  }
  return s;
}

const char* shape_name(GeomShape shape) {
  switch (shape) {
    case GeomShape::box: return "box";
    case GeomShape::sphere: return "sphere";
    case GeomShape::cylinder: return "cylinder";
    case GeomShape::capsule: return "capsule";
    case GeomShape::mesh:
    default: return "mesh";
  }
}

}  // namespace

std::vector<BinGeometry> bin_layout(const SceneConfig& scene) {
  std::vector<BinGeometry> bins;
  const double pitch = scene.bin_inner_size_x_m + 2 * scene.bin_wall_thickness_m + scene.bin_gap_m;
  for (int i = 0; i < scene.bin_count; ++i) {
    BinGeometry b;
    b.center_x_m = (i - (scene.bin_count - 1) / 2.0) * pitch;
    b.center_y_m = 0.0;
    b.inner_size_x_m = scene.bin_inner_size_x_m;
    b.inner_size_y_m = scene.bin_inner_size_y_m;
    b.wall_height_m = scene.bin_wall_height_m;
    b.wall_thickness_m = scene.bin_wall_thickness_m;
    bins.push_back(b);
  }
  return bins;
}

int scene_body_count(std::size_t object_count) {
  return static_cast<int>(object_count) + 4;  // world, objects, gripper, two fingers
}

std::string scene_xml(const SimConfig& config, const std::vector<ObjectSpec>& objects) {
  const auto& physics = config.physics;
  using G = GripperGeometry;
  std::ostringstream x;
  x << "<mujoco model=\"pickahead\">\n"
    << "  <compiler angle=\"radian\" autolimits=\"true\"/>\n"
    // Elliptic cones with a high impratio keep friction grasps from slipping (STACK.md).
    << "  <option timestep=\"" << fmt(physics.timestep_s) << "\" cone=\"" << physics.cone << "\" impratio=\""
    << fmt(physics.impratio) << "\" solver=\"" << physics.solver << "\" iterations=\"" << physics.solver_iterations
    << "\" tolerance=\"" << fmt(physics.solver_tolerance) << "\"/>\n"
    // userdata: one sleep flag per body (contact_filter.hpp).
    << "  <size njmax=\"1500\" nconmax=\"400\" nuserdata=\"" << scene_body_count(objects.size()) << "\"/>\n"
    << "  <default>\n"
    << "    <geom condim=\"4\" friction=\"" << fmt(physics.object_friction) << " 0.005 0.0001\" solref=\""
    << fmt(physics.contact_time_constant_s) << " " << fmt(physics.contact_damping_ratio) << "\" solimp=\""
    << fmt(physics.contact_impedance_min) << " " << fmt(physics.contact_impedance_max) << " "
    << fmt(physics.contact_impedance_width_m) << "\"/>\n"
    << "    <default class=\"finger\">\n"
    // Finger contacts take the fingers' friction (priority; MuJoCo would take the larger of the two).
    << "      <geom condim=\"4\" priority=\"1\" friction=\"" << fmt(physics.finger_friction)
    << " 0.01 0.0001\" group=\""
    << group_gripper << "\" conaffinity=\"" << conaffinity_touching_sleepers << "\" rgba=\"0.3 0.3 0.3 1\"/>\n"
    << "    </default>\n"
    << "  </default>\n";

  x << "  <asset>\n";
  for (std::size_t i = 0; i < objects.size(); ++i) {
    for (std::size_t j = 0; j < objects[i].geoms.size(); ++j) {
      const auto& g = objects[i].geoms[j];
      if (g.shape != GeomShape::mesh) continue;
      x << "    <mesh name=\"mesh" << i << "_" << j << "\" vertex=\""
        << vec(g.mesh_vertices.data(), static_cast<int>(g.mesh_vertices.size())) << "\"/>\n";
    }
  }
  x << "  </asset>\n";

  // condim 6: the floor decides the contact's dimension too, and round shapes need rolling friction on it.
  const std::string bin_surface = " priority=\"1\" condim=\"6\" friction=\"" + fmt(physics.bin_friction) + " 0.005 0.0001\"";
  x << "  <worldbody>\n"
    // The bin's plastic (floor and walls) takes its own friction against the objects (priority).
    << "    <geom name=\"floor\" type=\"plane\" size=\"2 2 0.1\"" << bin_surface << " group=\"" << group_static
    << "\" rgba=\"0.55 0.55 0.55 1\"/>\n";
  const auto bins = bin_layout(config.scene);
  for (std::size_t b = 0; b < bins.size(); ++b) {
    const auto& bin = bins[b];
    const double hx = bin.inner_size_x_m / 2, hy = bin.inner_size_y_m / 2, t = bin.wall_thickness_m / 2,
                 hz = bin.wall_height_m / 2;
    const double walls[4][6] = {
        {bin.center_x_m - hx - t, bin.center_y_m, hz, t, hy + 2 * t, hz},
        {bin.center_x_m + hx + t, bin.center_y_m, hz, t, hy + 2 * t, hz},
        {bin.center_x_m, bin.center_y_m - hy - t, hz, hx, t, hz},
        {bin.center_x_m, bin.center_y_m + hy + t, hz, hx, t, hz},
    };
    for (int w = 0; w < 4; ++w) {
      x << "    <geom name=\"bin" << b << "_wall" << w << "\" type=\"box\" pos=\"" << vec(walls[w], 3) << "\" size=\""
        << vec(walls[w] + 3, 3) << "\"" << bin_surface << " group=\"" << group_static << "\" rgba=\"0.2 0.35 0.6 1\"/>\n";
    }
  }

  for (std::size_t i = 0; i < objects.size(); ++i) {
    const auto& o = objects[i];
    // Objects start parked far from the bins; the caller places them.
    x << "    <body name=\"object" << i << "\" pos=\"" << fmt(3.0 + 0.2 * static_cast<double>(i)) << " 3 0.1\">\n"
      << "      <freejoint/>\n";
    for (std::size_t j = 0; j < o.geoms.size(); ++j) {
      const auto& g = o.geoms[j];
      x << "      <geom type=\"" << shape_name(g.shape) << "\"";
      // Round shapes roll: with stiff contacts nothing else slows them (a sphere rolled on for seconds on
      // the flat floor), so they get rolling friction (condim 6), as on a real bin floor.
      if (g.shape == GeomShape::sphere || g.shape == GeomShape::cylinder || g.shape == GeomShape::capsule) {
        x << " condim=\"6\"";
      }
      if (g.shape == GeomShape::mesh) {
        x << " mesh=\"mesh" << i << "_" << j << "\"";
      } else {
        const int n = g.shape == GeomShape::box ? 3 : g.shape == GeomShape::sphere ? 1 : 2;
        x << " size=\"" << vec(g.size.data(), n) << "\"";
      }
      x << " pos=\"" << vec(g.pos.data(), 3) << "\" quat=\"" << vec(g.quat.data(), 4) << "\" density=\""
        << fmt(o.density_kg_per_m3) << "\" group=\"" << group_objects << "\" contype=\"" << contact_bit_awake
        << "\" conaffinity=\"" << conaffinity_touching_sleepers << "\" rgba=\"" << vec(o.rgba.data(), 4)
        << "\"/>\n";
    }
    x << "    </body>\n";
  }

  // Floating gripper: slides x, y, z and a yaw hinge, body origin at the finger tips' height and centre.
  const double palm_z = 2 * G::finger_half_length_m + 0.02;
  const double tip_radius = finger_tip_radius_m;
  const double pad_half_length = G::finger_half_length_m - tip_radius / 2;
  x << "    <body name=\"gripper\" pos=\"0 0 0\">\n"
    << "      <joint name=\"gx\" type=\"slide\" axis=\"1 0 0\" damping=\"80\"/>\n"
    << "      <joint name=\"gy\" type=\"slide\" axis=\"0 1 0\" damping=\"80\"/>\n"
    << "      <joint name=\"gz\" type=\"slide\" axis=\"0 0 1\" damping=\"80\"/>\n"
    << "      <joint name=\"ga\" type=\"hinge\" axis=\"0 0 1\" damping=\"0.3\"/>\n"
    << "      <geom name=\"palm\" type=\"box\" size=\"0.06 0.015 0.02\" pos=\"0 0 " << fmt(palm_z) << "\" mass=\""
    << fmt(palm_mass_kg) << "\" group=\"" << group_gripper << "\" conaffinity=\"" << conaffinity_touching_sleepers
    << "\" rgba=\"0.9 0.9 0.9 1\"/>\n";
  for (const int side : {-1, 1}) {
    const char* name = side < 0 ? "fl" : "fr";
    x << "      <body name=\"finger_" << name << "\">\n"
      << "        <joint name=\"" << name << "\" type=\"slide\" axis=\"" << side << " 0 0\" range=\"0 "
      << fmt(G::max_opening_m / 2) << "\" damping=\"" << fmt(finger_damping_n_s_per_m) << "\"/>\n"
      // A box above a rounded tip (a capsule across the finger's width): a tip that lands on an edge
      // slides off it, and fingers closing just below an object's top edge press on its rounding and
      // slip off instead of holding it by a few mm.
      << "        <geom class=\"finger\" name=\"pad_" << name << "\" type=\"box\" size=\"" << fmt(G::finger_half_thickness_m)
      << " " << fmt(G::finger_half_width_m) << " " << fmt(pad_half_length) << "\" pos=\""
      << fmt(side * G::finger_half_thickness_m) << " 0 " << fmt(tip_radius + pad_half_length) << "\" mass=\""
      << fmt(finger_mass_kg) << "\"/>\n"
      << "        <geom class=\"finger\" name=\"tip_" << name << "\" type=\"capsule\" size=\"" << fmt(tip_radius) << " "
      << fmt(G::finger_half_width_m - tip_radius) << "\" pos=\"" << fmt(side * G::finger_half_thickness_m) << " 0 "
      << fmt(tip_radius) << "\" quat=\"0.70710678 0.70710678 0 0\" mass=\"0.001\"/>\n"
      << "      </body>\n";
  }
  x << "    </body>\n"
    << "  </worldbody>\n"
    << "  <contact><exclude body1=\"finger_fl\" body2=\"finger_fr\"/></contact>\n"
    << "  <actuator>\n"
    << "    <position name=\"ax\" joint=\"gx\" kp=\"3000\"/>\n"
    << "    <position name=\"ay\" joint=\"gy\" kp=\"3000\"/>\n"
    << "    <position name=\"az\" joint=\"gz\" kp=\"3000\"/>\n"
    << "    <position name=\"aa\" joint=\"ga\" kp=\"20\"/>\n"
    // Fingers squeeze with a limited force (the servo saturates a few mm behind a blocked finger).
    << "    <position name=\"afl\" joint=\"fl\" kp=\"" << fmt(finger_servo_gain_n_per_m) << "\" forcerange=\""
    << fmt(-physics.grasp_force_n) << " " << fmt(physics.grasp_force_n) << "\"/>\n"
    << "    <position name=\"afr\" joint=\"fr\" kp=\"" << fmt(finger_servo_gain_n_per_m) << "\" forcerange=\""
    << fmt(-physics.grasp_force_n) << " " << fmt(physics.grasp_force_n) << "\"/>\n"
    << "  </actuator>\n"
    << "</mujoco>\n";
  return x.str();
}

}  // namespace pickahead::sim
