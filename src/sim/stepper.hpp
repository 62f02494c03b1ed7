#pragma once
// Stepping a World: one physics step with blow-up detection, timed runs, and the scripted motions of the
// gripper's position servos (internal to the sim module).

#include <cstdint>
#include <vector>

#include "sim_world.hpp"

namespace pickahead::sim {

// Thrown by the stepper when the physics blows up; the action is then undone.
struct BlowUp {};

// Which part of the contact force on the gripper stops a guarded motion: its upward component (a descent),
// or its horizontal magnitude (a sideways motion; the original's shift reacts on the force in x/y).
enum class ResistingForce { upward, horizontal };

struct GuardedStop {
  bool by_force = false;  // else the motion reached its goal
  double force_n = 0.0;   // the resisting force at the step the motion stopped (or ended)
  double peak_n = 0.0;    // the largest resisting force during the motion
};

class Stepper {
 public:
  Stepper(SimRobot::World& world, const PhysicsConfig& physics, long long& steps)
      : w_(world), m_(world.model), d_(world.data), physics_(physics), steps_(steps) {}

  void run(double seconds);
  void once();

  // In `seconds`, puts to sleep the objects that are slow then and now and not held (sleep_all_but_held).
  // A pause this long tells resting objects from ones that just begin to tip over (a 0.01 s pause let
  // one sleep that then fell 4 mm when woken).
  void sleep_resting_objects_in(double seconds);

  // Moves the position targets of actuators `act` (with joint qpos addresses `qpos`) linearly to `goal`
  // at `speed`, then waits until the joints are within `tolerance` of it, for at most `max_wait_s`
  // (a gripper blocked by an object never gets there).
  void move(const int* act, const int* qpos, const double* goal, int n, double speed, double tolerance = 0.002,
            double max_wait_s = 0.04);
  // The same along a minimum-jerk (quintic) profile: zero velocity and acceleration at both ends, peak
  // speed at most `speed` and peak acceleration at most `acceleration` (m/s^2).
  void move_smoothly(const int* act, const int* qpos, const double* goal, int n, double speed, double acceleration,
                     double tolerance = 0.002, double max_wait_s = 0.04);

  // A guarded motion, as the real arm's force reaction makes it: linear like move(), but it stops as soon
  // as the contact force on the gripper resisting the motion exceeds `stop_force_n` (the position targets
  // then stay where they were at that step, so the gripper keeps pressing as an arm holding its stopped
  // pose does). Without a stop it ends at `goal` (a floor the arm never passes) and waits as move() does.
  GuardedStop move_guarded(const int* act, const int* qpos, const double* goal, int n, double speed,
                           ResistingForce resisting, double stop_force_n);

 private:
  void hold_where_stopped(const int* act, const int* qpos, int n, ResistingForce resisting, double force_n);
  // Steps through s(t) in [0, 1] over `duration_s` from `start` to `goal`, then waits as move() does.
  void follow(const int* act, const int* qpos, const double* start, const double* goal, int n, double duration_s,
              double (*profile)(double), double tolerance, double max_wait_s);

  SimRobot::World& w_;
  const mjModel* m_;
  mjData* d_;
  const PhysicsConfig& physics_;
  long long& steps_;
  int sleep_countdown_ = 0;  // steps until sleep_resting_objects_in acts; 0 = nothing pending
  std::vector<std::uint8_t> slow_before_;
};

}  // namespace pickahead::sim
