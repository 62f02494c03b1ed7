#pragma once
// A MuJoCo simulation of the bins, the objects, a parallel-jaw gripper like the Franka Hand and an
// orthographic top-down depth camera, behind the Robot interface.

#include <array>
#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "pickahead/image/png_io.hpp"
#include "pickahead/robot/robot.hpp"
#include "pickahead/sim/object_sets.hpp"
#include "pickahead/sim/sim_config.hpp"

namespace pickahead::sim {

// Counters of things that go wrong in a simulation; they are reported, never hidden.
struct SimStatistics {
  int physics_resets = 0;   // blow-ups restored to the state before the action
  int objects_lost = 0;     // objects that left the bins (each is dropped back at the next action)
  int refused_actions = 0;  // actions refused because the fingers would hit a bin wall
  long long physics_steps = 0;
};

// Where one object is, for tests and ground truth.
struct ObjectState {
  std::string family;
  double x = 0, y = 0, z = 0;  // body origin, meters
  double yaw = 0;              // rotation of the body x axis about world +z, radians
  int bin = -1;                // the bin whose inner area contains (x, y), -1 for none
};

// The parts of an action, in order (a grasp: descent .. release; a shift: descent, sideways, retreat).
enum class ActionPhase { descent, close, lift, carry, release, sideways, retreat, settle };
inline constexpr int action_phase_count = 8;
const char* to_string(ActionPhase phase);

// What the last execute() did, as the simulation measures it: for tests and `experiment physics` only (a
// real robot knows its forces, not the penetrations). Forces are contact forces on the gripper, N.
struct ActionTrace {
  double target_z_m = 0.0;            // the computed finger tip height: the descent's floor
  double descent_stop_z_m = 0.0;      // finger tip height where it ended
  bool descent_stopped_by_force = false;  // else it reached target_z_m
  double descent_stop_force_n = 0.0;  // upward force at the step it stopped
  double descent_peak_force_n = 0.0;  // largest upward force during the descent and the pause after a stop
  double finger_peak_speed_m_per_s = 0.0;  // grasp: fastest finger while closing
  double release_speed_m_per_s = 0.0; // grasp that held: fastest held object when the fingers opened
  // Of any object into the floor, a wall or another object, at any step of the action (the settle
  // after it included), m.
  double deepest_penetration_m = 0.0;
  ActionPhase deepest_penetration_phase = ActionPhase::descent;
  long long physics_steps = 0;        // of the action, the settle after it included
  std::array<long long, action_phase_count> phase_steps{};  // physics steps of each ActionPhase
};

class Stepper;  // internal: steps a SimRobot::World

class SimRobot final : public Robot {
 public:
  // Builds the scene and drops scene.object_count objects of the set into bin 0, or places an arranged
  // scene (row3, arranged_scenes.hpp). Throws std::invalid_argument when the scene cannot hold them,
  // ConfigError for a bad config.
  explicit SimRobot(const SimConfig& config);
  ~SimRobot() override;
  SimRobot(const SimRobot&) = delete;
  SimRobot& operator=(const SimRobot&) = delete;

  int bin_count() const override;
  BinGeometry bin(int index) const override;
  OrthographicImage take_image(int bin) override;
  // render_depth without the sensor model (which alone draws from the scene's random generator).
  std::optional<OrthographicImage> ground_truth_image(int bin) override { return render_depth(bin, false); }
  Outcome execute(const Action& action) override;
  double robot_time_s() const override { return robot_time_s_; }
  const RobotTimeModel& time_model() const override { return config_.time; }
  // The world's dynamic state (MuJoCo's step inputs and the poses read between actions, the sleeping
  // objects), robot time, the random generator, statistics(): a copy of arrays, about 25 kB for 40
  // cubes (about 3 us into reused memory; the first touch of fresh memory costs about 80 us). Valid until
  // the objects are replaced (place_objects, drop_objects).
  std::shared_ptr<const RobotState> save_state() const override;
  // Afterwards every action, image and query gives what it gave after save_state(). Throws
  // std::invalid_argument for a state of another robot, of an earlier scene of this one, or not of a
  // SimRobot.
  void restore_state(const RobotState& state) override;
  // FNV-1a over everything save_state() holds: equal after a restore, different after almost any action.
  std::uint64_t state_hash() const;

  // The same view as take_image, in colour, for people; costs no robot time.
  RgbImage take_color_image(int bin);
  // A depth image without robot time and without the sensor model (ground truth).
  OrthographicImage render_depth(int bin, bool sensor_model);

  // Test and experiment hooks (not on a real robot).
  // Replaces all objects by the given ones, placed at (x, y, yaw) on the floor of `bin` and settled.
  struct Placement {
    ObjectSpec object;
    double x = 0, y = 0, yaw = 0;
  };
  void place_objects(int bin, const std::vector<Placement>& placements);
  // The same with each object in whichever bin contains its (x, y) (std::invalid_argument if none does).
  void place_objects(const std::vector<Placement>& placements);
  // Drops `count` random objects of the set into `bin` (other objects are removed).
  void drop_objects(int bin, ObjectSet set, int count);
  std::vector<ObjectState> objects() const;
  // Wakes every object (objects at rest away from an action sleep, see PhysicsConfig::awake_radius_m)
  // and settles; returns the largest displacement of an object that slept, m: shows that nothing sleeps
  // unsupported.
  double settle_all_awake();
  // Sets the velocity of object `index` (objects() order) as MuJoCo's free joint holds it: linear m/s in
  // the world frame, then angular rad/s in the body frame; wakes it. E.g. to reproduce a numerical spin.
  // Throws std::out_of_range for a bad index.
  void set_object_velocity(std::size_t index, const std::array<double, 6>& velocity);
  int objects_in_bin(int bin) const;
  // MuJoCo's model in its binary file format (mj_saveModel): tests check that acting leaves it constant.
  std::vector<unsigned char> model_bytes() const;
  const SimStatistics& statistics() const { return statistics_; }
  const ActionTrace& last_action_trace() const;
  // The deepest penetration among the contacts between objects, floor and walls now, m (a settled
  // scene's objects rest on contacts this deep).
  double deepest_penetration_m() const;
  const SimConfig& config() const { return config_; }

  struct World;  // MuJoCo model and data, kept out of the header (opaque)

 private:
  void rebuild(const std::vector<ObjectSpec>& objects);
  OrthographicImage camera_geometry(int bin) const;  // image size, density, range and pose; no pixels
  // `carried`: set to the objects in the acting bin when a held grasp sets off for the other bin.
  Outcome execute_grasp(const Action& action, std::vector<char>& carried);
  Outcome execute_shift(const Action& action);
  // The motions that both primitives share (actions.cpp). The guarded descent of the fingers, `finger_q`
  // from the centre, to the action's z, stopping on `stop_force_n`.
  void descend_guarded(Stepper& stepper, const Pose& pose, double finger_q, double stop_force_n);
  void close_fingers(Stepper& stepper);  // at the hand's speed, each until it presses with the grasp force
  void release(Stepper& stepper);        // once slow, opening at the hand's speed
  // Steps until the awake objects rest, for at most physics.settle_max_s; false if it blew up (the world
  // is then back as it was, objects stopped).
  bool settle();
  // Drops the objects outside the bins back into `bin`; returns how many. Counts them in
  // statistics().objects_lost unless report_lost_objects already did.
  int reset_lost_objects(int bin);
  void report_lost_objects();  // counts the objects that are outside the bins now

  SimConfig config_;
  std::unique_ptr<World> world_;
  std::mt19937_64 rng_;
  double robot_time_s_ = 0.0;
  SimStatistics statistics_;
  bool settled_by_last_action_ = false;  // nothing has moved since execute() settled the world
};

}  // namespace pickahead::sim
