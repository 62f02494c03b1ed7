// Cost of one plan (planning/planner.hpp) with M's candidates (LearnedProposer) and T (TransitionPlanningModel),
// from the ideal image of a bin of 40 `blocks` (seed 1000) or 25 `mixed` objects, with the shipped models.
// Args: depth, branching, scene (0: blocks, 1: mixed). Depth 5 with branching 3 is 364 nodes (121 inner).
// Counters: nodes, inner nodes (M's maps and candidates) and nodes per second.
//   pickahead_bench --benchmark_filter=BM_Plan

#include <benchmark/benchmark.h>

#include <filesystem>

#include "pickahead/planning/planning_models.hpp"
#include "bench_scenes.hpp"

namespace pickahead {
namespace {

void BM_Plan(benchmark::State& state) {
  static const BinScene scenes[] = {bin_scene("blocks", 40, 1000), mixed_bin_scene()};
  const BinScene& scene = scenes[state.range(2)];
  const ManipulationModelHandle manipulation = ManipulationModelHandle::load(PICKAHEAD_MODELS_DIR "/manipulation.pt");
  const std::string shipped = PICKAHEAD_MODELS_DIR "/transition-bicycle.pt";
  const TransitionModelHandle transition = std::filesystem::exists(shipped) ? TransitionModelHandle::load(shipped)
                                                                            : TransitionModelHandle::create(TransitionModelConfig{}, 1);
  TransitionPredictor predictor(transition, 20, 1, planning_patch_config());
  LearnedProposer proposer(manipulation, LearnedPolicyConfig{});
  TransitionPlanningModel model(predictor);
  PlannerConfig config;
  config.depth = static_cast<int>(state.range(0));
  config.branching = static_cast<int>(state.range(1));
  config.candidates = std::max(5, config.branching);
  config.node_budget = 100000;
  Planner planner(proposer, model, config);
  const Observation root = Observation::measured(scene.image, 0, scene.bin);
  std::mt19937_64 rng(1);
  double nodes = 0.0, inner = 0.0, propose_s = 0.0, expand_s = 0.0;
  for (auto _ : state) {
    const Plan plan = planner.plan(root, rng);
    nodes += static_cast<double>(plan.nodes.size());
    propose_s += plan.propose_time_s;
    expand_s += plan.expand_time_s;
    for (const PlanNode& n : plan.nodes) inner += n.expanded ? 1.0 : 0.0;
  }
  state.counters["nodes"] = benchmark::Counter(nodes, benchmark::Counter::kAvgIterations);
  state.counters["inner_nodes"] = benchmark::Counter(inner, benchmark::Counter::kAvgIterations);
  state.counters["propose_s"] = benchmark::Counter(propose_s, benchmark::Counter::kAvgIterations);
  state.counters["expand_s"] = benchmark::Counter(expand_s, benchmark::Counter::kAvgIterations);
  state.counters["nodes_per_s"] = benchmark::Counter(nodes, benchmark::Counter::kIsRate);
  state.SetLabel(state.range(2) == 0 ? "blocks 40" : "mixed 25");
}
BENCHMARK(BM_Plan)->Args({4, 3, 0})->Args({5, 3, 0})->Args({5, 3, 1})->Unit(benchmark::kSecond)->Iterations(2);

}  // namespace
}  // namespace pickahead
