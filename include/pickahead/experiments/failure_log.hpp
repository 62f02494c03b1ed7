#pragma once
// Failed grasps of the grasp-rate experiment as pictures (one each and a grid) and a JSON list, to look
// at where a policy fails.

#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pickahead/experiments/grasp_rate.hpp"
#include "pickahead/image/png_io.hpp"

namespace pickahead {

class GraspFailureLog {
 public:
  // Writes into `directory` (created); an empty directory logs nothing.
  explicit GraspFailureLog(std::string directory);
  // A picture failure-SEED-INDEX.png of a failed grasp (grasp_picture) and its entry in the list;
  // successful grasps are ignored.
  void add(const GraspAttempt& attempt);
  // Writes failures.json and failures.png (the pictures in rows of `per_row`); returns how many failures
  // there were.
  std::size_t finish(int per_row = 8) const;

 private:
  std::string directory_;
  std::vector<RgbImage> pictures_;
  nlohmann::json list_ = nlohmann::json::array();
};

}  // namespace pickahead
