#include "stepper.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace pickahead::sim {

void Stepper::run(double seconds) {
  const int n = std::max(1, static_cast<int>(std::lround(seconds / m_->opt.timestep)));
  for (int i = 0; i < n; ++i) once();
}

void Stepper::once() {
  if (!w_.step(physics_)) throw BlowUp{};
  ++steps_;
  if (w_.tracing) {
    const double penetration = w_.deepest_object_penetration();
    if (penetration > w_.trace.deepest_penetration_m) {
      w_.trace.deepest_penetration_m = penetration;
      w_.trace.deepest_penetration_phase = w_.phase;
    }
    ++w_.trace.phase_steps[static_cast<std::size_t>(w_.phase)];
  }
  if (sleep_countdown_ > 0 && --sleep_countdown_ == 0) {
    w_.sleep_all_but_held(physics_.settle_speed_m_per_s, slow_before_);
  }
}

void Stepper::sleep_resting_objects_in(double seconds) {
  slow_before_ = w_.slow_objects(physics_.settle_speed_m_per_s);
  sleep_countdown_ = std::max(1, static_cast<int>(std::lround(seconds / m_->opt.timestep)));
}

namespace {
double linear(double t) { return t; }
// Minimum jerk: s = 10 t^3 - 15 t^4 + 6 t^5; peak ds/dt 15/8, peak d2s/dt2 10 / sqrt(3).
double minimum_jerk(double t) { return t * t * t * (10.0 + t * (-15.0 + 6.0 * t)); }
constexpr double minimum_jerk_peak_speed = 1.875;
constexpr double minimum_jerk_peak_acceleration = 5.7735026918962576;
}  // namespace

void Stepper::move(const int* act, const int* qpos, const double* goal, int n, double speed, double tolerance,
                   double max_wait_s) {
  double start[4], distance = 0.0;
  for (int k = 0; k < n; ++k) {
    start[k] = d_->ctrl[act[k]];
    distance = std::max(distance, std::abs(goal[k] - start[k]));
  }
  follow(act, qpos, start, goal, n, distance / speed, linear, tolerance, max_wait_s);
}

void Stepper::move_smoothly(const int* act, const int* qpos, const double* goal, int n, double speed,
                            double acceleration, double tolerance, double max_wait_s) {
  double start[4], squared = 0.0;
  for (int k = 0; k < n; ++k) {
    start[k] = d_->ctrl[act[k]];
    squared += (goal[k] - start[k]) * (goal[k] - start[k]);
  }
  const double distance = std::sqrt(squared);  // along the straight line, so both limits hold in space
  const double duration_s = std::max(minimum_jerk_peak_speed * distance / speed,
                                     std::sqrt(minimum_jerk_peak_acceleration * distance / acceleration));
  follow(act, qpos, start, goal, n, duration_s, minimum_jerk, tolerance, max_wait_s);
}

void Stepper::follow(const int* act, const int* qpos, const double* start, const double* goal, int n,
                     double duration_s, double (*profile)(double), double tolerance, double max_wait_s) {
  const int steps = static_cast<int>(std::ceil(duration_s / m_->opt.timestep));
  for (int s = 1; s <= steps; ++s) {
    const double t = profile(static_cast<double>(s) / steps);
    for (int k = 0; k < n; ++k) d_->ctrl[act[k]] = start[k] + t * (goal[k] - start[k]);
    once();
  }
  for (int k = 0; k < n; ++k) d_->ctrl[act[k]] = goal[k];
  const int max_wait = static_cast<int>(max_wait_s / m_->opt.timestep);
  for (int s = 0; s < max_wait; ++s) {
    double error = 0.0;
    for (int k = 0; k < n; ++k) error = std::max(error, std::abs(d_->qpos[qpos[k]] - goal[k]));
    if (error < tolerance) break;
    once();
  }
}

void Stepper::hold_where_stopped(const int* act, const int* qpos, int n, ResistingForce resisting, double force_n) {
  // The servos' targets lead the joints by what moving against the damping takes: left there, they
  // would press on by that much more. A stopped arm holds where it is instead, pressing down as hard as
  // it did at the stop (a descent: the z servo, act[0], sits force/kp below the joint), or not at all
  // sideways.
  for (int k = 0; k < n; ++k) d_->ctrl[act[k]] = d_->qpos[qpos[k]];
  if (resisting == ResistingForce::upward) d_->ctrl[act[0]] -= force_n / m_->actuator_gainprm[act[0] * mjNGAIN];
}

GuardedStop Stepper::move_guarded(const int* act, const int* qpos, const double* goal, int n, double speed,
                                  ResistingForce resisting, double stop_force_n) {
  double start[4], distance = 0.0;
  for (int k = 0; k < n; ++k) {
    start[k] = d_->ctrl[act[k]];
    distance = std::max(distance, std::abs(goal[k] - start[k]));
  }
  GuardedStop stop;
  // One step, then the force reaction; true when it stopped the motion.
  const auto step_and_react = [&] {
    once();
    const std::array<double, 3> f = w_.gripper_contact_force();
    stop.force_n = resisting == ResistingForce::upward ? f[2] : std::hypot(f[0], f[1]);
    stop.peak_n = std::max(stop.peak_n, stop.force_n);
    if (stop.force_n <= stop_force_n) return false;
    stop.by_force = true;
    hold_where_stopped(act, qpos, n, resisting, stop.force_n);
    return true;
  };
  const int steps = std::max(1, static_cast<int>(std::ceil(distance / speed / m_->opt.timestep)));
  for (int s = 1; s <= steps; ++s) {
    const double t = static_cast<double>(s) / steps;
    for (int k = 0; k < n; ++k) d_->ctrl[act[k]] = start[k] + t * (goal[k] - start[k]);
    if (step_and_react()) return stop;
  }
  // At the goal's targets: wait for the joints (a blocked gripper presses until the force stops it).
  constexpr double arrived_m = 0.001, max_wait_s = 0.04;
  for (int s = 0; s < static_cast<int>(max_wait_s / m_->opt.timestep); ++s) {
    double error = 0.0;
    for (int k = 0; k < n; ++k) error = std::max(error, std::abs(d_->qpos[qpos[k]] - goal[k]));
    if (error < arrived_m || step_and_react()) break;
  }
  return stop;
}

}  // namespace pickahead::sim
