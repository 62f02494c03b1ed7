#pragma once
// Is M's type head calibrated? Over the successful grasps of a dataset, its predicted share of "two or
// more" objects, q = p(two or more) / (p(one) + p(two or more)) of the grasp's window (what the
// `multiple` objective uses), against the actual share of grasps that took two or more (the dataset's
// type labels), in bins of q. Also each primitive's attempts and success rate, and its share of
// several-object grasps. LibTorch-free (M through its handle).

#include <array>
#include <vector>

#include <nlohmann/json.hpp>

#include "pickahead/learning/training_set.hpp"
#include "pickahead/models/manipulation_model_handle.hpp"

namespace pickahead {

struct TypeCalibrationBin {
  double q_from = 0.0, q_to = 0.0;  // predicted share in [q_from, q_to)
  int grasps = 0;                   // successful grasps whose q falls here
  double mean_predicted = 0.0;      // mean q of them
  double actual_share = 0.0;        // share of them that took two or more objects
};

struct PrimitiveCounts {
  int attempts = 0;
  int successes = 0;
  int several = 0;  // successes that took two or more objects
};

struct TypeCalibration {
  std::vector<TypeCalibrationBin> bins;
  int successful_grasps = 0;
  double mean_predicted = 0.0;   // over all successful grasps
  double actual_share = 0.0;
  double brier_score = 0.0;      // mean (q - [two or more])^2
  double expected_calibration_error = 0.0;  // sum over bins of |mean q - actual share| x their share of grasps
  std::array<PrimitiveCounts, grasp_primitive_count> primitives{};
  nlohmann::json to_json() const;
};

// `bin_count` equal bins of q over [0, 1]. Windows are evaluated in batches of `batch` windows.
TypeCalibration type_calibration(const TrainingSet& set, const ManipulationModelHandle& model, int bin_count = 10,
                                 int batch = 512);

}  // namespace pickahead
