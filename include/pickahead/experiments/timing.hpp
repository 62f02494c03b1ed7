#pragma once
// Experiment "timing": the wall time of the main computations on this machine, with the given models on
// a fresh scene: the simulated camera and physics, M's reward maps and the policy's choice, T's
// prediction, one whole prediction step and one plan. Each is repeated; the rows have the median and the
// range. (Google Benchmark, `make bench`, measures the same parts in finer detail.)

#include <nlohmann/json.hpp>

#include "pickahead/core/config_schema.hpp"
#include "pickahead/experiments/registry.hpp"

namespace pickahead {

struct TimingSettings {
  int repeats = 5;     // timed runs of each part (plans and resets: half)
  int plan_depth = 4;  // depth of the timed plan

  static const ConfigSchema<TimingSettings>& schema();
};

// Needs inputs.robots, the scene's seed, M and T (with their paths) and N. The result's fields: objects,
// count, seed, model, transition, torch_threads and rows ({name, repeats, median_ms, min_ms, max_ms}).
nlohmann::json run_timing(const TimingSettings& settings, const ExperimentInputs& inputs);

// Its registration (registry.hpp).
ExperimentEntry timing_experiment();

}  // namespace pickahead
