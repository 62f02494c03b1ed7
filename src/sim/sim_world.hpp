#pragma once
// The MuJoCo side of SimRobot: model and data, sleeping objects, stepping with blow-up detection and
// the scripted gripper motions (internal to the sim module).

#include <mujoco/mujoco.h>

#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "pickahead/sim/sim_robot.hpp"

namespace pickahead::sim {

// Loads the generated MJCF text; throws std::runtime_error with MuJoCo's message.
mjModel* load_model_from_string(const std::string& xml);

// Where a grasped object is released: the same place relative to the other bin, but well inside its walls,
// so that an object hanging out of the fingers does not land on a wall.
std::array<double, 2> drop_point(const BinGeometry& from, const BinGeometry& to, double x, double y);

// What of a World later actions depend on (World::snapshot). MuJoCo's inputs to a step (qpos, qvel,
// act, ctrl, qacc_warmstart, the applied forces, time, userdata = the sleep flags) and the poses that
// the code reads before the next mj_forward or mj_step recomputes them: body and geom poses (objects(),
// the image, which objects sleep at the start of an action). They are of the last step's start, not of
// qpos, so mj_forward would not give them back. Contacts and constraint rows are recomputed before
// they are read. About 25 kB for 40 cubes, where mjData's buffer alone (mj_copyData) is 36 MB.
struct WorldSnapshot {
  std::vector<mjtNum> numbers;  // the arrays of for_each_saved_array, in its order
  std::array<mjWarningStat, mjNWARNING> warnings{};
  std::vector<double> sleep_qpos;
  std::vector<char> reported_lost;
};

struct SimRobot::World {
  const mjModel* model = nullptr;  // constant once loaded; what changes is in `data`
  mjData* data = nullptr;
  // Unique over all Worlds of the process: a saved state belongs to one scene (a rebuild makes another).
  std::uint64_t scene_id = 0;
  std::vector<ObjectSpec> objects;
  std::vector<int> object_body, object_qpos, object_dof;
  int gripper_body = -1;
  int gripper_qpos[4] = {}, gripper_dof[4] = {}, finger_qpos[2] = {}, finger_dof[2] = {};
  int act_xyz_a[4] = {}, act_finger[2] = {};
  double gripper_mass_kg = 0.0;
  std::vector<bool> camera_groups;

  // Sleeping objects (like the islands of later MuJoCo versions): an object at rest away from the action
  // is held in place and collides only with awake geoms, so a resting pile costs no constraint rows.
  // It wakes as soon as the gripper or a moving object touches it. Whether it sleeps is a flag in
  // data->userdata (contact_filter.hpp).
  std::vector<double> sleep_qpos;  // 7 per object
  std::vector<int> geom_object;    // object index of each geom, -1 for others

  // State at the start of an action, for recovery from a blow-up. Always saved anew before it is used,
  // so not part of a snapshot.
  std::vector<double> saved_qpos, saved_qvel, saved_ctrl;
  double saved_time = 0.0;
  std::vector<char> saved_asleep;         // which objects slept, and where
  std::vector<double> saved_sleep_qpos;

  World() = default;
  World(const World&) = delete;
  World& operator=(const World&) = delete;
  ~World();

  int joint(const char* name) const;
  int actuator(const char* name) const;

  void save();
  // Back to the saved state, sleepers included, with the objects at rest. In one novel scene a thin rod
  // spun about its own axis at 207 rad/s (just above the blow-up bound) when an action began; restoring
  // that velocity made the first step of every later action blow up again (33 resets in a row). Objects
  // are meant to rest between actions, so the restore stops them.
  void restore();

  WorldSnapshot snapshot() const;
  std::size_t saved_number_count() const;  // of WorldSnapshot::numbers
  // Back to a snapshot of this world (std::invalid_argument if its sizes are not this model's).
  void restore(const WorldSnapshot& snapshot);

  bool is_asleep(std::size_t i) const;
  std::vector<char> sleep_flags() const;  // is_asleep of every object
  void set_asleep(std::size_t i, bool sleep);
  void wake_all();
  // Wakes the sleepers whose bounding sphere comes within `gap_m` of that of an object that has moved
  // more than `moved_m` since `start_positions` (object_positions() then), at its old or its new place:
  // an object frozen while it leant on one that the action took away or pushed, or while it began to tip
  // over, must fall now. Returns how many woke.
  int wake_sleepers_near_moved(const std::vector<double>& start_positions, double moved_m, double gap_m);
  double object_speed(std::size_t i) const;
  // Puts to sleep the objects at rest farther than `radius` from every point in `centers` (x, y pairs).
  void sleep_far_from(const std::vector<std::array<double, 2>>& centers, double radius, double rest_speed);
  // Objects slower than rest_speed now (1) or not (0).
  std::vector<std::uint8_t> slow_objects(double rest_speed) const;
  // Puts to sleep every object at rest that the gripper does not hold. Objects linked to the gripper by
  // a chain of contacts (what it holds, and whatever lies on that) stay awake, so nothing sleeps in the
  // air. Once the gripper has lifted out of a pile, the pile's objects near the grasp need no simulating
  // unless something moving touches them (step() wakes them then): carrying over a bin of 40 cubes
  // costs about half as much per step. slow_before: slow_objects() some steps earlier; an object must
  // be slow at both times (not at the top of a bounce, as in settle()).
  void sleep_all_but_held(double rest_speed, const std::vector<std::uint8_t>& slow_before);

  // One physics step with the gripper's gravity compensated by hand (MuJoCo 2.2.2 has no gravcomp).
  // Returns false on a blow-up.
  bool step(const PhysicsConfig& physics);

  double gripper_q(int k) const { return data->qpos[gripper_qpos[k]]; }
  double opening() const { return data->qpos[finger_qpos[0]] + data->qpos[finger_qpos[1]]; }

  // Kinematic placement of the empty gripper (never used while it holds an object).
  void teleport_gripper(double x, double y, double z, double a, double finger_q);
  bool gripper_touches_anything() const;
  bool object_outside_bins(int i, const std::vector<BinGeometry>& bins) const;
  std::vector<double> object_positions() const;  // x, y, z of each body origin
  // How many of the objects flagged in `candidates` are in `bin` to stay, after the settle: inside its
  // inner area, lower than its walls (body origin), and too slow to get out over a wall.
  int count_staying_inside(const std::vector<char>& candidates, const BinGeometry& bin) const;

  // Contact sensing (contact_sensing.cpp).
  // The net contact force on the gripper (palm and fingers) from everything else, world frame, N: what a
  // wrist force/torque sensor or the Franka's external force estimate sees. Squeezing a held object
  // cancels out between the fingers. Valid after a step (the constraint forces are the step's).
  std::array<double, 3> gripper_contact_force() const;
  // The deepest penetration among the contacts that do not involve the gripper (object into floor, wall
  // or another object), m; 0 without such contacts.
  double deepest_object_penetration() const;
  // Objects in contact with the gripper (what it holds), by index.
  std::vector<std::size_t> objects_touching_gripper() const;
  // The lowest point of the objects' geoms (m above the floor; spheres, capsules and cylinders by their
  // bounding boxes, meshes by their bounding spheres) and a grid of (x, y) points over the area they cover.
  std::pair<double, std::vector<std::array<double, 2>>> lowest_point_and_footprint(
      const std::vector<std::size_t>& object_indices) const;
  // The highest point of the objects, walls and floor straight below any of the (x, y) points, m above
  // the floor (rays from above; the gripper and `ignored_objects` are not seen).
  double highest_point_below(const std::vector<std::array<double, 2>>& points,
                             const std::vector<std::size_t>& ignored_objects = {}) const;
  // What the current action has done, recorded while `tracing` (SimRobot::last_action_trace).
  ActionTrace trace;
  bool tracing = false;
  ActionPhase phase = ActionPhase::descent;  // of the action being traced

  // Objects outside the bins already counted as lost, at the end of the action they left in; the reset
  // that puts them back does not count them again.
  std::vector<char> reported_lost;
};

}  // namespace pickahead::sim
