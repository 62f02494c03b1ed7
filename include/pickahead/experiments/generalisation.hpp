#pragma once
// Experiment "predictions" (Fig. 1 and 6, `predict --out-dir`): prediction sequences, several actions
// ahead from one image, predicted against true images; and experiment "generalisation" (Fig. 8): the
// single-object policy's grasp rate on objects never seen (the novel set), and such sequences on them.

#include <nlohmann/json.hpp>

#include "pickahead/core/config_schema.hpp"
#include "pickahead/experiments/grasp_rate.hpp"
#include "pickahead/experiments/prediction_sequence.hpp"
#include "pickahead/experiments/registry.hpp"

namespace pickahead {

struct PredictionsSettings {
  int sequences = 3;                             // scenes seed, seed + 1, ...
  int steps = PredictionSequenceConfig{}.steps;  // actions after the one image

  static const ConfigSchema<PredictionsSettings>& schema();
};

struct GeneralisationSettings {
  int episodes = GraspRateConfig{}.episodes;   // grasp-rate episodes (seeds seed, seed + 1, ...)
  int grasps = GraspRateConfig{}.grasps;       // objects to take out per episode
  int sequences = 3;                           // prediction sequences (scenes seed, seed + 1, ...)
  int steps = PredictionSequenceConfig{}.steps;  // actions after the one image

  static const ConfigSchema<GeneralisationSettings>& schema();
};

// The rows of a sequence's picture.
inline constexpr const char* sequence_picture_columns =
    "rows: steps; columns: true image | predicted image | |error| 0-20 mm | sigma";

// A sequence's settings: `steps` actions, acting greedily (`single` without shifts, inputs.policy over
// it), N = inputs.samples, the scene inputs.seed.
PredictionSequenceConfig prediction_sequence_config(int steps, const ExperimentInputs& inputs);

// `sequences` sequences of `steps` actions on the scenes inputs.seed, + 1, ... (prediction_sequence_config)
// with M and T: a picture of each, sequence-SEED.png in
// inputs.out, and {"sequences", "by_step" (means per step), "pictures"}. Each sequence is a part
// "sequence" ({"seed", "steps"}) as it is done.
nlohmann::json run_prediction_sequences(int sequences, int steps, const ExperimentInputs& inputs);

// The sequences' result and objects, count, seed.
nlohmann::json run_predictions(const PredictionsSettings& settings, const ExperimentInputs& inputs);

// Needs the scene, M (its path in inputs.policy) and T. The result: the grasp rate's fields (a part
// "grasp_rate" when measured), the sequences' and objects, count, grasps, seed, model, transition.
nlohmann::json run_generalisation(const GeneralisationSettings& settings, const ExperimentInputs& inputs);

// Their registrations (registry.hpp).
ExperimentEntry predictions_experiment();
ExperimentEntry generalisation_experiment();

}  // namespace pickahead
