// SimRobot's actions: the grasp and shift primitives, and what follows every action (parking the
// gripper, putting back lost objects, settling).
#include "pickahead/sim/sim_robot.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include "pickahead/robot/gripper.hpp"
#include "sim_robot_motion.hpp"
#include "sim_world.hpp"

namespace pickahead::sim {

namespace {

constexpr double finger_squeeze_m = -0.005;  // commanded past closed so the fingers keep squeezing
constexpr double finger_rest_speed_m_per_s = 0.01;  // a closing finger slower than this has stopped
constexpr int max_wake_rounds = 6;           // rounds of waking sleepers next to moved objects, per action
constexpr double moved_object_m = 0.001;     // an object that moved more than this during an action...
constexpr double wake_gap_m = 0.005;         // ...wakes the sleepers whose bounding spheres come this close

}  // namespace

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
