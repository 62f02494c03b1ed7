#include "pickahead/experiments/registry.hpp"

#include <algorithm>

#include "pickahead/experiments/generalisation.hpp"
#include "pickahead/experiments/timing.hpp"

namespace pickahead {

nlohmann::json ExperimentEntry::to_json() const {
  nlohmann::json j = {{"name", name},   {"title", title},          {"what", what},
                      {"paper", paper}, {"command", command},      {"result_fields", result_fields}};
  if (reproduce_step > 0) j["reproduce"] = {{"stage", reproduce_stage()}, {"step", reproduce_step},
                                            {"arguments", reproduce_arguments}};
  return j;
}

const std::vector<ExperimentEntry>& experiment_registry() {
  // Reproduce arguments are shell words in scripts/reproduce's variables: "$M" (models), "$D" (data), "$R"
  // (results), quoted as paths; the sizes ($bb, $fig7, ...) and $policy (a policy config for the toy sizes)
  // unquoted, as they hold several words.
  static const std::vector<ExperimentEntry> entries = {
      {"box-and-blocks", "Box and Blocks with prediction (Table I)",
       "Objects moved from one bin to the other in 120 s of robot time, with and without predicting the images between "
       "measurements.",
       "Table I", "experiment box-and-blocks", {"rows", "episodes", "seed", "objects", "count", "duration_s", "models"}, 4,
       "--model \"$M/manipulation.pt\" --multiple-model \"$M/manipulation-multiple.pt\" --transition \"$M/transition-bicycle.pt\" "
       "--pix2pix \"$M/transition-pix2pix.pt\" --vae \"$M/transition-vae.pt\" --prediction-config \"$M/prediction.json\" "
       "--seed 1000 $bb $policy --out \"$R/box-and-blocks\""},
      {"grasp-rate-vs-step", "Grasp rate over the prediction step (Fig. 7)",
       "How the grasp rate and the reward uncertainty σ_a² change with each action predicted since the last image; the "
       "fit gives t* (eq. 9) and σ_image².",
       "Fig. 7, eq. 9", "experiment grasp-rate-vs-step",
       {"steps", "fit", "t_star", "sigma_image2", "alpha", "attempts", "grasp_rate", "seed", "episodes"}, 3,
       // It derives sigma_image^2 for the loop: models/prediction.json of this run, before the rows that predict.
       "--model \"$M/manipulation.pt\" --transition \"$M/transition-bicycle.pt\" --objects mixed --count 25 $fig7 $policy "
       "--seed 200 --alpha 1 --no-sigma-forms --out \"$R/grasp-rate-vs-step\" --write-prediction-config \"$M/prediction.json\""},
      {"transition", "The transition model on held-out pairs (Fig. 5)",
       "Predicted against true windows after an action, for the learned models and the baselines.", "Fig. 5",
       "experiment transition", {"models", "pairs", "databases", "seed"}, 2,
       "--all --db \"$D/t-heldout-mixed.db\" \"$D/t-heldout-blocks.db\" --models \"$M/transition-bicycle.pt\" "
       "\"$M/transition-pix2pix.pt\" \"$M/transition-vae.pt\" --pairs $transition_pairs --samples $samples --seed 1000 "
       "--out \"$R/transition\""},
      {"planning", "Planning ahead: three cubes in a row",
       "Actions to empty a bin of three touching cubes, greedy against planning with T (and with the simulator).",
       "IV-D", "experiment planning", {"greedy", "planned", "planner", "seed", "max_actions"}, 5,
       "--scene row3 --model \"$M/manipulation.pt\" --transition \"$M/transition-bicycle.pt\" --prediction-config "
       "\"$M/prediction.json\" $planning $policy --seed 1000 --out \"$R/planning\""},
      predictions_experiment(),
      generalisation_experiment(),
      {"calibration", "Calibration of the estimated reward and σ",
       "Reliability of ψ and of ψ − α σ_a at each prediction step.", "IV-B", "experiment calibration",
       {"calibration", "sigma_calibration", "steps", "alpha", "seed"}, 6,
       "--model \"$M/manipulation.pt\" --transition \"$M/transition-bicycle.pt\" --objects mixed --count 25 $calibration "
       "$policy --seed 1000 --alpha 1 --no-sigma-forms --out \"$R/calibration\""},
      timing_experiment(),
      {"physics", "Fidelity of the simulation",
       "Penetrations, the forces the descents stop at, how far grasps disturb the objects left, edge grasps, shifts "
       "that drag and push, release speeds, and row3's need for a shift: each figure beside its bound.",
       "(the simulation behind every figure)", "experiment physics", {"rows", "details", "all_within", "seed", "row3"}, 9,
       "--model \"$M/manipulation.pt\" $physics $policy --seed 1000 --out \"$R/physics\""},
      {"learning-curve", "Learning by itself", "The grasp rate of the self-supervised collection over its actions.",
       "III-A (self-supervised learning)", "dataset curve", {"points", "block_actions", "db"}, 1,
       "\"$D/m.db\" --block $curve_block --out-dir \"$R/learning-curve\""},
  };
  return entries;
}

const ExperimentEntry* find_experiment(std::string_view name) {
  for (const ExperimentEntry& entry : experiment_registry()) {
    if (entry.name == name) return &entry;
  }
  return nullptr;
}

std::vector<const ExperimentEntry*> reproduce_stages() {
  std::vector<const ExperimentEntry*> stages;
  for (const ExperimentEntry& entry : experiment_registry()) {
    if (entry.reproduce_step > 0) stages.push_back(&entry);
  }
  std::stable_sort(stages.begin(), stages.end(),
                   [](const ExperimentEntry* a, const ExperimentEntry* b) { return a->reproduce_step < b->reproduce_step; });
  return stages;
}

}  // namespace pickahead
