#pragma once
// The one acting loop of pickahead: observe -> choose -> execute -> observe ... on a `Robot`.
// Box and Blocks, the grasp-rate experiment, self-supervised collection and multi-step prediction are
// all this loop with other settings, another policy, an observer that records what the caller needs,
// and (for prediction) an ObservationPredictor that predicts the next state instead of measuring it.
//
// One iteration:
//  1. Without a current state, measure one: an image of the bin being worked (costs t_I of robot time;
//     the loop ends when that would exceed the duration).
//  2. On a measured image whose bin looks empty (bin_looks_empty) the policy is not asked. Otherwise
//     the policy decides on the state.
//  3. No action: on a measured image the bin is empty, the loop goes to the next bin (and ends when every
//     bin in a row was empty); on a predicted state it takes a new image instead (a prediction never says
//     "empty"). An action chosen on a predicted state whose sigma_a^2 exceeds
//     LoopSettings::image_above_sigma2 is not executed either: the loop takes a new image.
//  4. Execute (unless its robot time would exceed the duration). A refused action (fingers would hit a
//     wall, no robot time) is told to the policy, which decides again on the same state, at most
//     max_refusals_per_image times; then the loop takes a new image.
//  5. After an executed action: the predictor's prediction of the next state, or a new image of the same
//     bin; then the observer's on_step, with the state before and after (after is null when the loop ends
//     without a next state, unless observe_after_last_action asks for one).

#include <cstdint>
#include <limits>
#include <optional>
#include <random>
#include <vector>

#include "pickahead/agent/observation.hpp"
#include "pickahead/agent/policy.hpp"
#include "pickahead/robot/robot.hpp"

namespace pickahead {

struct LoopSettings {
  double duration_s = std::numeric_limits<double>::infinity();  // robot time budget
  int max_actions = std::numeric_limits<int>::max();             // executed actions (grasps and shifts)
  int stop_after_grasp_successes = std::numeric_limits<int>::max();
  int stop_after_failed_grasps_in_a_row = std::numeric_limits<int>::max();
  std::vector<int> bins;           // bins to work, in switching order, starting with the first; empty: all
  int max_refusals_per_image = 20; // refused actions on one state before a new image is taken
  // Make the state after the last action too (an image, or a prediction): collection stores it.
  bool observe_after_last_action = false;
  // On a predicted state: a new image instead of an action whose sigma_a^2 is above this (reward^2).
  double image_above_sigma2 = std::numeric_limits<double>::infinity();
};

// One executed action (refused ones are not steps).
struct Step {
  int index = 0;                    // executed actions before this one in the run
  const Observation* before = nullptr;
  Choice choice;
  Outcome outcome;
  const Observation* after = nullptr;  // the next state (measured or predicted), or null (see header)
};

// What the callers record: dataset rows, counters, pictures. Every method is optional.
class LoopObserver {
 public:
  virtual ~LoopObserver() = default;
  // Every measured image, before the policy sees it.
  virtual void on_image(const Observation& /*measured*/) {}
  virtual void on_step(const Step& /*step*/) {}
  virtual void on_refused(const Observation& /*state*/, const Choice& /*choice*/) {}
};

// Predicts the state after an executed action instead of measuring it (paper III-E).
class ObservationPredictor {
 public:
  virtual ~ObservationPredictor() = default;
  // The state after `choice` was executed with `outcome` as the robot measured it, predicted from
  // `before`; nothing to take a new image instead.
  virtual std::optional<Observation> predict(const Observation& before, const Choice& choice,
                                             const Outcome& outcome) = 0;
};

// Counters every caller reports.
struct LoopResult {
  int actions = 0;           // executed grasps and shifts
  int grasp_attempts = 0;
  int grasp_successes = 0;   // grasps the robot measured as holding an object
  int picks = 0;             // objects the simulation found at rest in the other bin (0 on a real robot)
  int shifts = 0;
  int images = 0;            // measured images
  int predicted_actions = 0; // actions chosen on a predicted state
  int refused = 0;           // refused actions (no robot time)
  int bin_switches = 0;
  int objects_lost = 0;
  int physics_resets = 0;
  double robot_time_s = 0.0; // used by this run
  // By prediction step t (index; 0: on a measured image), grasps executed on a state t actions after its
  // image, and how many of them succeeded.
  std::vector<int> grasp_attempts_by_step;
  std::vector<int> grasp_successes_by_step;

  int blind_grasps() const;  // grasps on predicted states (t >= 1)

  double grasp_rate() const { return grasp_attempts ? static_cast<double>(grasp_successes) / grasp_attempts : 0.0; }
};

// Runs the loop on `robot` from its current state; resets the policy first. `observer` and `predictor`
// may be null. Throws std::invalid_argument naming the value for a bin index outside the robot's bins.
LoopResult run_acting_loop(Robot& robot, Policy& policy, const LoopSettings& settings, std::mt19937_64& rng,
                           LoopObserver* observer = nullptr, ObservationPredictor* predictor = nullptr);

}  // namespace pickahead
