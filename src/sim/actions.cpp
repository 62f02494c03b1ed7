// SimRobot's actions: the grasp and shift primitives, and what follows every action (parking the
// gripper, putting back lost objects, settling).
#include "pickahead/sim/sim_robot.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include "pickahead/robot/gripper.hpp"
#include "scene_xml.hpp"
#include "sim_robot_motion.hpp"
#include "sim_world.hpp"
#include "stepper.hpp"

namespace pickahead::sim {

namespace {

constexpr double finger_squeeze_m = -0.005;  // commanded past closed so the fingers keep squeezing
constexpr double finger_rest_speed_m_per_s = 0.01;  // a closing finger slower than this has stopped
constexpr int max_wake_rounds = 6;           // rounds of waking sleepers next to moved objects, per action
constexpr double moved_object_m = 0.001;     // an object that moved more than this during an action...
constexpr double wake_gap_m = 0.005;         // ...wakes the sleepers whose bounding spheres come this close
constexpr double shift_lift_m = 0.04;        // a shift ends this far above where its descent stopped
constexpr double stop_pause_s = 0.02;        // at rest after a descent stopped by the force

// Points (x, y) under both fingers of a gripper at pose (x, y, a) whose fingers stand `finger_q` from
// the centre: a 3 x 5 grid over each finger's footprint.
std::vector<std::array<double, 2>> finger_footprint(const Pose& pose, double finger_q) {
  using G = GripperGeometry;
  const double c = std::cos(pose.a), s = std::sin(pose.a);
  std::vector<std::array<double, 2>> points;
  for (const double side : {-1.0, 1.0}) {
    for (const double across : {0.1, 0.5, 0.9}) {
      for (const double along : {-0.9, -0.45, 0.0, 0.45, 0.9}) {
        const double gx = side * (finger_q + across * 2 * G::finger_half_thickness_m);
        const double gy = along * G::finger_half_width_m;
        points.push_back({pose.x + c * gx - s * gy, pose.y + s * gx + c * gy});
      }
    }
  }
  return points;
}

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
  world_->trace = ActionTrace{};
  if (fingers_hit_wall(action, bin(action.bin))) {
    ++statistics_.refused_actions;
    outcome.refused_collision = true;
    return outcome;
  }
  auto& w = *world_;
  w.trace.target_z_m = action.pose.z;
  w.tracing = true;
  const long long steps_before = statistics_.physics_steps;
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
    if (is_grasp(action.primitive)) w.phase = ActionPhase::release;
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
  w.phase = ActionPhase::settle;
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
  w.tracing = false;
  w.trace.physics_steps = statistics_.physics_steps - steps_before;
  outcome.robot_time_s = config_.time.cost_of(action.primitive);
  robot_time_s_ += outcome.robot_time_s;
  return outcome;
}


void SimRobot::descend_guarded(Stepper& stepper, const Pose& pose, double finger_q, double stop_force_n) {
  auto& w = *world_;
  const auto& physics = config_.physics;
  // Nothing is in the way down to approach_clearance_m above the highest point under the fingers: the
  // guarded descent starts there (a slow descent from higher up would touch nothing more).
  const double highest = w.highest_point_below(finger_footprint(pose, finger_q));
  double z = std::max(pose.z, highest) + physics.approach_clearance_m;
  for (;; z += 0.005) {  // an object leaning over the footprint, or the palm
    w.teleport_gripper(pose.x, pose.y, z, pose.a, finger_q);
    if (!w.gripper_touches_anything() || z > physics.lift_height_m) break;
  }
  ActionTrace& trace = w.trace;
  w.phase = ActionPhase::descent;
  const int z_act[1] = {w.act_xyz_a[2]};
  const int z_qpos[1] = {w.gripper_qpos[2]};
  const double floor_z[1] = {pose.z};
  const GuardedStop stop =
      stepper.move_guarded(z_act, z_qpos, floor_z, 1, physics.descend_speed_m_per_s, ResistingForce::upward, stop_force_n);
  trace.descent_stopped_by_force = stop.by_force;
  trace.descent_stop_force_n = stop.force_n;
  trace.descent_peak_force_n = stop.peak_n;
  // The arm comes to rest where it stopped before it goes on, as after a reaction of the real arm's; the
  // force it then presses with is the stop's overshoot.
  if (stop.by_force) {
    for (int s = 0; s < static_cast<int>(std::lround(stop_pause_s / w.model->opt.timestep)); ++s) {
      stepper.once();
      trace.descent_peak_force_n = std::max(trace.descent_peak_force_n, w.gripper_contact_force()[2]);
    }
  }
  trace.descent_stop_z_m = w.gripper_q(2);
}

void SimRobot::close_fingers(Stepper& stepper) {
  auto& w = *world_;
  const auto& physics = config_.physics;
  const double dt = w.model->opt.timestep;
  const double finger_step_m = physics.finger_speed_m_per_s / 2 * dt;  // each finger makes half the opening
  // A finger whose servo target trails it by this much presses with the full grasp force.
  const double pressing_lag_m = physics.grasp_force_n / finger_servo_gain_n_per_m;
  const int max_steps = static_cast<int>(
      std::ceil(GripperGeometry::max_opening_m / 2 / finger_step_m + 0.2 / dt));
  w.phase = ActionPhase::close;
  for (int s = 0; s < max_steps; ++s) {
    bool done = true;
    for (int k = 0; k < 2; ++k) {
      double& target = w.data->ctrl[w.act_finger[k]];
      const double q = w.data->qpos[w.finger_qpos[k]];
      const bool pressing = q - target >= 0.9 * pressing_lag_m;
      // Closed on nothing once the target reaches the fully closed finger (the hold below squeezes on).
      if (!pressing && target > 0.0) {
        target = std::max(0.0, target - finger_step_m);
        done = false;
      }
      const double speed = std::abs(w.data->qvel[w.finger_dof[k]]);
      w.trace.finger_peak_speed_m_per_s = std::max(w.trace.finger_peak_speed_m_per_s, speed);
      if (speed >= finger_rest_speed_m_per_s) done = false;
    }
    if (done) break;
    stepper.once();
  }
  // Hold: past closed, so that the servo stays saturated at the grasp force, and a finger whose object
  // slips out closes (the opening then shows the grasp failed).
  for (int k = 0; k < 2; ++k) w.data->ctrl[w.act_finger[k]] = finger_squeeze_m;
}

Outcome SimRobot::execute_grasp(const Action& action, std::vector<char>& carried) {
  auto& w = *world_;
  const auto& physics = config_.physics;
  Stepper stepper(w, physics, statistics_.physics_steps);
  const auto& pose = action.pose;
  descend_guarded(stepper, pose, pre_shaped_opening_m(action.primitive) / 2, physics.grasp_stop_force_n);
  close_fingers(stepper);

  // Lift; the opening is read once the arm has come to rest above the bin, as on the real robot.
  w.phase = ActionPhase::lift;
  const int xyz_act[3] = {w.act_xyz_a[0], w.act_xyz_a[1], w.act_xyz_a[2]};
  const int xyz_qpos[3] = {w.gripper_qpos[0], w.gripper_qpos[1], w.gripper_qpos[2]};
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
  // The carry is jerk-limited, as a real arm's motion is: it arrives at rest.
  w.phase = ActionPhase::carry;
  stepper.move_smoothly(xyz_act, xyz_qpos, carry, 3, physics.carry_speed_m_per_s, physics.held_acceleration_m_per_s2,
                        0.002, 0.1);
  release(stepper);
  return outcome;
}

void SimRobot::release(Stepper& stepper) {
  auto& w = *world_;
  const auto& physics = config_.physics;
  const double dt = w.model->opt.timestep;
  const auto fastest_held = [&] {
    double fastest = 0.0;
    for (const std::size_t i : w.objects_touching_gripper()) fastest = std::max(fastest, w.object_speed(i));
    return fastest;
  };
  const auto gripper_speed = [&] {
    return std::max({std::abs(w.data->qvel[w.gripper_dof[0]]), std::abs(w.data->qvel[w.gripper_dof[1]]),
                     std::abs(w.data->qvel[w.gripper_dof[2]])});
  };
  // Lower what it holds to release_clearance_m above what lies below it: dropped from the carry's
  // height, a cube hits the floor at 1.4 m/s and, in one time step, sinks 3 mm into it before the contact
  // stops it; a real arm places into a bin too.
  w.phase = ActionPhase::release;
  const std::vector<std::size_t> held = w.objects_touching_gripper();
  if (!held.empty()) {
    const auto [lowest, footprint] = w.lowest_point_and_footprint(held);
    const double drop_m = lowest - w.highest_point_below(footprint, held) - physics.release_clearance_m;
    if (drop_m > 0.0) {
      const int xyz_act[3] = {w.act_xyz_a[0], w.act_xyz_a[1], w.act_xyz_a[2]};
      const int xyz_qpos[3] = {w.gripper_qpos[0], w.gripper_qpos[1], w.gripper_qpos[2]};
      const double down[3] = {w.data->ctrl[xyz_act[0]], w.data->ctrl[xyz_act[1]], w.data->ctrl[xyz_act[2]] - drop_m};
      stepper.move_smoothly(xyz_act, xyz_qpos, down, 3, physics.lift_speed_m_per_s, physics.held_acceleration_m_per_s2,
                            0.002, 0.1);
    }
  }
  // An object let go at speed flies out of the bin: open once the gripper and what it holds are slow.
  for (int s = 0; s < static_cast<int>(physics.release_wait_max_s / dt); ++s) {
    if (gripper_speed() < physics.release_speed_m_per_s && fastest_held() < physics.release_speed_m_per_s) break;
    stepper.once();
  }
  w.trace.release_speed_m_per_s = fastest_held();
  // Open at the hand's speed until nothing touches the fingers (at most a fully open hand).
  const double finger_step_m = physics.finger_speed_m_per_s / 2 * dt;
  for (int k = 0; k < 2; ++k) w.data->ctrl[w.act_finger[k]] = std::max(0.0, w.data->qpos[w.finger_qpos[k]]);
  while (w.data->ctrl[w.act_finger[0]] < GripperGeometry::max_opening_m / 2 && !w.objects_touching_gripper().empty()) {
    for (int k = 0; k < 2; ++k) {
      double& target = w.data->ctrl[w.act_finger[k]];
      target = std::min(GripperGeometry::max_opening_m / 2, target + finger_step_m);
    }
    stepper.once();
  }
}

Outcome SimRobot::execute_shift(const Action& action) {
  auto& w = *world_;
  const auto& physics = config_.physics;
  Stepper stepper(w, physics, statistics_.physics_steps);
  const auto& pose = action.pose;
  // Closed fingers: the servo holds them shut, past closed.
  descend_guarded(stepper, pose, 0.0, physics.shift_stop_force_n);
  for (int k = 0; k < 2; ++k) w.data->ctrl[w.act_finger[k]] = finger_squeeze_m;
  // Sideways from where the descent stopped, pressing as it was then.
  w.phase = ActionPhase::sideways;
  const int xy_act[2] = {w.act_xyz_a[0], w.act_xyz_a[1]};
  const int xy_qpos[2] = {w.gripper_qpos[0], w.gripper_qpos[1]};
  const double c = std::cos(pose.a), s = std::sin(pose.a);
  const double dx = action.primitive == Primitive::shift_x ? c : -s;
  const double dy = action.primitive == Primitive::shift_x ? s : c;
  const double end[2] = {pose.x + shift_distance_m * dx, pose.y + shift_distance_m * dy};
  stepper.move_guarded(xy_act, xy_qpos, end, 2, physics.shift_speed_m_per_s, ResistingForce::horizontal,
                       physics.shift_side_stop_force_n);
  const int xyz_act[3] = {w.act_xyz_a[0], w.act_xyz_a[1], w.act_xyz_a[2]};
  const int xyz_qpos[3] = {w.gripper_qpos[0], w.gripper_qpos[1], w.gripper_qpos[2]};
  w.phase = ActionPhase::retreat;
  const double up[3] = {w.data->ctrl[xy_act[0]], w.data->ctrl[xy_act[1]], w.data->ctrl[w.act_xyz_a[2]] + shift_lift_m};
  stepper.move(xyz_act, xyz_qpos, up, 3, physics.lift_speed_m_per_s);
  Outcome outcome;
  outcome.final_opening_m = w.opening();
  return outcome;
}

}  // namespace pickahead::sim
