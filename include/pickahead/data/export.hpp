#pragma once
// Export of a dataset to plain files, for tools that do not read SQLite (training scripts, viewers).

#include <cstdint>
#include <string>

#include "pickahead/data/dataset.hpp"

namespace pickahead {

struct ExportOptions {
  ActionFilter filter{};  // which actions to export (default: all)
};

struct ExportSummary {
  std::int64_t actions = 0;  // rows written to index.csv
  std::int64_t images = 0;   // PNG files written (shared images are written once)
};

// Writes into out_dir (created if missing):
//   image_<id>.png  every image an exported action refers to, as a 16-bit depth PNG (write_depth_png),
//                   named by image id (zero-padded to 6 digits), so a shared image is written once;
//   index.csv       one row per action: action_id, episode_id, step, x_m, y_m, z_m, a_rad, primitive
//                   (name), reward, final_opening_m, image_before, image_after (file names in out_dir).
// index.csv is written last, under a temporary name that is then renamed, so an index.csv never names a
// file that is missing. Existing files of the same names are overwritten. Throws std::runtime_error
// naming the directory or file that could not be written.
// Window crops around the actions are not exported yet; the images are the full camera images.
ExportSummary export_dataset(const Dataset& dataset, const std::string& out_dir, const ExportOptions& options = {});

}  // namespace pickahead
