#include "pickahead/experiments/failure_log.hpp"

#include <algorithm>
#include <filesystem>

#include "pickahead/image/colormap.hpp"
#include "pickahead/core/atomic_file.hpp"

namespace pickahead {

GraspFailureLog::GraspFailureLog(std::string directory) : directory_(std::move(directory)) {
  if (!directory_.empty()) std::filesystem::create_directories(directory_);
}

void GraspFailureLog::add(const GraspAttempt& attempt) {
  if (directory_.empty() || attempt.outcome.reward > 0.5) return;
  const std::string name =
      "failure-" + std::to_string(attempt.episode_seed) + "-" + std::to_string(attempt.action_index) + ".png";
  RgbImage picture = grasp_picture(*attempt.image, attempt.action);
  write_rgb_png((std::filesystem::path(directory_) / name).string(), picture);
  pictures_.push_back(std::move(picture));
  const Pose& p = attempt.action.pose;
  list_.push_back({{"picture", name},
                   {"seed", attempt.episode_seed},
                   {"action_index", attempt.action_index},
                   {"primitive", std::string(to_string(attempt.action.primitive))},
                   {"x_m", p.x}, {"y_m", p.y}, {"z_m", p.z}, {"a_rad", p.a},
                   {"estimated_reward", attempt.estimated_reward ? nlohmann::json(*attempt.estimated_reward) : nlohmann::json()},
                   {"final_opening_m", attempt.outcome.final_opening_m},
                   {"objects_lost", attempt.outcome.objects_lost},
                   {"physics_reset", attempt.outcome.physics_reset}});
}

std::size_t GraspFailureLog::finish(int per_row) const {
  if (directory_.empty()) return 0;
  write_file_atomically(std::filesystem::path(directory_) / "failures.json", list_.dump(1) + "\n");
  if (pictures_.empty()) return 0;
  const auto row_size = static_cast<std::size_t>(per_row);
  std::vector<RgbImage> rows;
  for (std::size_t i = 0; i < pictures_.size(); i += row_size) {
    std::vector<RgbImage> row(pictures_.begin() + static_cast<std::ptrdiff_t>(i),
                              pictures_.begin() + static_cast<std::ptrdiff_t>(std::min(pictures_.size(), i + row_size)));
    while (row.size() < row_size) {  // white fill keeps the rows equally wide
      row.push_back({row.front().width, row.front().height, std::vector<std::uint8_t>(row.front().rgb.size(), 255)});
    }
    rows.push_back(hconcat(row));
  }
  write_rgb_png((std::filesystem::path(directory_) / "failures.png").string(), vconcat(rows));
  return pictures_.size();
}

}  // namespace pickahead
