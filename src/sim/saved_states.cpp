// SimRobot's saved states (Robot::save_state) and the hash of its whole state.
#include "pickahead/sim/sim_robot.hpp"

#include <sstream>
#include <stdexcept>
#include <string>

#include "sim_world.hpp"

namespace pickahead::sim {

namespace {

class SimRobotState final : public RobotState {
 public:
  const SimRobot* robot = nullptr;
  std::uint64_t scene_id = 0;
  WorldSnapshot world;
  std::mt19937_64 rng;
  double robot_time_s = 0.0;
  SimStatistics statistics;
  bool settled_by_last_action = false;
};

class Fnv1a {
 public:
  void add_bytes(const void* bytes, std::size_t size) {
    const auto* p = static_cast<const unsigned char*>(bytes);
    for (std::size_t i = 0; i < size; ++i) hash_ = (hash_ ^ p[i]) * 1099511628211ull;
  }
  template <class T>
  void add(const T& value) {
    add_bytes(&value, sizeof value);
  }
  template <class T>
  void add_all(const std::vector<T>& values) {
    add(values.size());
    add_bytes(values.data(), values.size() * sizeof(T));
  }
  std::uint64_t value() const { return hash_; }

 private:
  std::uint64_t hash_ = 14695981039346656037ull;
};

std::uint64_t hash_of(const SimRobotState& s) {
  Fnv1a h;
  h.add_all(s.world.numbers);
  for (const mjWarningStat& w : s.world.warnings) {
    h.add(w.lastinfo);
    h.add(w.number);
  }
  h.add_all(s.world.sleep_qpos);
  h.add_all(s.world.reported_lost);
  std::ostringstream rng_state;
  rng_state << s.rng;
  const std::string rng_text = rng_state.str();
  h.add_bytes(rng_text.data(), rng_text.size());
  h.add(s.robot_time_s);
  h.add(s.statistics.physics_resets);
  h.add(s.statistics.objects_lost);
  h.add(s.statistics.refused_actions);
  h.add(s.statistics.physics_steps);
  h.add(s.settled_by_last_action);
  return h.value();
}

}  // namespace

std::shared_ptr<const RobotState> SimRobot::save_state() const {
  auto state = std::make_shared<SimRobotState>();
  state->robot = this;
  state->scene_id = world_->scene_id;
  state->world = world_->snapshot();
  state->rng = rng_;
  state->robot_time_s = robot_time_s_;
  state->statistics = statistics_;
  state->settled_by_last_action = settled_by_last_action_;
  return state;
}

void SimRobot::restore_state(const RobotState& state) {
  const auto* s = dynamic_cast<const SimRobotState*>(&state);
  if (s == nullptr) throw std::invalid_argument("SimRobot::restore_state: the state is not of a SimRobot");
  if (s->robot != this) {
    throw std::invalid_argument("SimRobot::restore_state: the state is of another SimRobot (scene " +
                                std::to_string(s->scene_id) + "), not of this one (scene " +
                                std::to_string(world_->scene_id) + ")");
  }
  if (s->scene_id != world_->scene_id) {
    throw std::invalid_argument("SimRobot::restore_state: the state is of scene " + std::to_string(s->scene_id) +
                                " of this robot, whose objects have been replaced since (scene " +
                                std::to_string(world_->scene_id) + " now)");
  }
  world_->restore(s->world);
  rng_ = s->rng;
  robot_time_s_ = s->robot_time_s;
  statistics_ = s->statistics;
  settled_by_last_action_ = s->settled_by_last_action;
}

std::uint64_t SimRobot::state_hash() const {
  return hash_of(static_cast<const SimRobotState&>(*save_state()));
}

}  // namespace pickahead::sim
