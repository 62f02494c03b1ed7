// The learned side of planning: M's candidates and T's predictions (planning_models.hpp).
#include "pickahead/planning/planning_models.hpp"

#include <stdexcept>


namespace pickahead {

namespace {

constexpr int fewest_samples = 2;  // TransitionPredictor's minimum: the most probable window and one sample

// The reward maps of a state, kept for its children.
struct MapsMemo final : ProposalMemo {
  RewardMapCache cache;
};

}  // namespace

TransitionPatchConfig planning_patch_config() {
  TransitionPatchConfig patch;
  patch.min_change_width_px = 3;
  return patch;
}

LearnedProposer::LearnedProposer(ManipulationModelHandle model, LearnedPolicyConfig config, CandidateSpread spread)
    : policy_(std::move(model), std::move(config)), spread_(spread) {}

void LearnedProposer::observe(const Action& action, const Outcome& outcome) { policy_.observe(action, outcome); }

std::vector<ActionProposer::Proposal> LearnedProposer::propose(const std::vector<Request>& requests, int count) {
  const ManipulationModelHandle& model = policy_.model();
  const LearnedPolicyConfig& config = policy_.config();
  std::vector<Proposal> proposals;
  for (const Request& request : requests) {
    const Observation& state = *request.state;
    auto memo = std::make_shared<MapsMemo>();
    // A child starts from its parent's maps: only the cells that see its patch are computed again.
    if (const auto* parent = dynamic_cast<const MapsMemo*>(request.parent)) memo->cache = parent->cache;
    const RewardMaps& maps = policy_maps(memo->cache, model, state, config);
    const std::optional<ActionUncertainty> uncertainty = exact_uncertainty(model, maps, state, config);
    Proposal proposal;
    for (const RankedAction& r : ranked_actions(maps, state.image, state.bin_geometry, state.bin, config, count, spread_,
                                                policy_.failed_grasps(), uncertainty ? &*uncertainty : nullptr)) {
      proposal.candidates.push_back({Choice{r.action, r.reward, r.sigma}, r.lower_bound});
    }
    proposal.memo = std::move(memo);
    proposals.push_back(std::move(proposal));
  }
  return proposals;
}

std::vector<PlanningModel::Result> TransitionPlanningModel::expand(const std::vector<Request>& requests) {
  std::vector<Result> results(requests.size());
  std::vector<TransitionPredictor::StateRequest> inner, leaves;
  for (std::size_t k = 0; k < requests.size(); ++k) {
    results[k].state = *requests[k].state;
    (requests[k].planned_on ? inner : leaves).push_back({&results[k].state, requests[k].choice.action, requests[k].reward});
  }
  if (!inner.empty()) predictor_.apply_batch(inner);
  if (!leaves.empty()) predictor_.apply_batch(leaves, fewest_samples);
  return results;
}

namespace {

std::unique_ptr<TransitionPredictor> planning_predictor(const std::optional<PlanningTransition>& transition) {
  if (!transition) return nullptr;
  return std::make_unique<TransitionPredictor>(TransitionModelHandle::load(transition->model_path), transition->samples,
                                               transition->seed, planning_patch_config());
}

std::unique_ptr<PlanningModel> planning_model(TransitionPredictor* predictor, Robot& robot) {
  if (predictor != nullptr) return std::make_unique<TransitionPlanningModel>(*predictor);
  return std::make_unique<SimulatorPlanningModel>(robot);
}

}  // namespace

PlanningSetup::PlanningSetup(ManipulationModelHandle manipulation, LearnedPolicyConfig policy,
                             const std::optional<PlanningTransition>& transition, Robot& robot, PlannerConfig config,
                             CandidateSpread spread)
    : proposer_(std::move(manipulation), std::move(policy), spread),
      predictor_(planning_predictor(transition)),
      model_(planning_model(predictor_.get(), robot)),
      planner_(proposer_, *model_, config, robot.time_model()) {}

}  // namespace pickahead
