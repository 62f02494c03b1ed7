// Planning with the simulator as the transition model (planning_models.hpp): LibTorch-free.
#include <stdexcept>

#include "pickahead/planning/planning_models.hpp"

namespace pickahead {

SimulatorPlanningModel::SimulatorPlanningModel(Robot& robot) : robot_(robot) {
  if (robot_.save_state() == nullptr) {
    throw std::invalid_argument("SimulatorPlanningModel: this robot cannot save its state (only a simulation can)");
  }
}

std::shared_ptr<const RobotState> SimulatorPlanningModel::root_world() {
  root_ = robot_.save_state();
  return root_;
}

std::vector<PlanningModel::Result> SimulatorPlanningModel::expand(const std::vector<Request>& requests) {
  std::vector<Result> results;
  for (const Request& request : requests) {
    if (request.world == nullptr) throw std::logic_error("SimulatorPlanningModel::expand: a state without its world");
    robot_.restore_state(*request.world);
    const Outcome outcome = robot_.execute(request.choice.action);
    ++simulated_actions_;
    Result result;
    result.refused = outcome.refused_collision;
    result.reward = outcome.reward;
    if (!result.refused) {
      const int bin = request.state->bin;
      std::optional<OrthographicImage> image = robot_.ground_truth_image(bin);
      if (!image) throw std::logic_error("SimulatorPlanningModel: the robot has no ground-truth image");
      result.state = Observation::measured(std::move(*image), bin, request.state->bin_geometry, request.state->image_number);
      result.world = robot_.save_state();
    }
    results.push_back(std::move(result));
  }
  return results;
}

void SimulatorPlanningModel::finish() {
  if (root_) robot_.restore_state(*root_);
  root_.reset();
}

}  // namespace pickahead
