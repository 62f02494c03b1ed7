#include "pickahead/data/export.hpp"

#include <cstdio>
#include <filesystem>
#include <sstream>
#include <set>
#include <stdexcept>

#include "pickahead/core/atomic_file.hpp"
#include "pickahead/image/format_exact.hpp"
#include "pickahead/image/png_io.hpp"

namespace pickahead {

namespace {

namespace fs = std::filesystem;

// Zero-padded so that a directory listing sorts the files by id.
std::string image_file_name(std::int64_t id) {
  char buffer[40];
  std::snprintf(buffer, sizeof(buffer), "image_%06lld.png", static_cast<long long>(id));
  return buffer;
}

}  // namespace

ExportSummary export_dataset(const Dataset& dataset, const std::string& out_dir, const ExportOptions& options) {
  const fs::path directory(out_dir);
  std::error_code error;
  fs::create_directories(directory, error);
  if (error) {
    throw std::runtime_error("export '" + out_dir + "': cannot create the directory (" + error.message() + ")");
  }

  const std::vector<ActionRecord> actions = dataset.actions(options.filter);
  ExportSummary summary;
  std::set<std::int64_t> written;
  for (const ActionRecord& record : actions) {
    for (const std::int64_t id : {record.image_before_id, record.image_after_id}) {
      if (!written.insert(id).second) continue;
      write_depth_png((directory / image_file_name(id)).string(), dataset.load_image(id));
      ++summary.images;
    }
  }

  // The index is written last and atomically (core/atomic_file.hpp), so that index.csv never names files
  // that were not written.
  std::ostringstream index;
  index << "action_id,episode_id,step,x_m,y_m,z_m,a_rad,primitive,reward,final_opening_m,image_before,image_after\n";
  for (const ActionRecord& r : actions) {
    const Pose& pose = r.action.pose;
    index << r.id << ',' << r.episode_id << ',' << r.step << ',' << format_exact(pose.x) << ',' << format_exact(pose.y)
          << ',' << format_exact(pose.z) << ',' << format_exact(pose.a) << ',' << to_string(r.action.primitive) << ','
          << format_exact(r.outcome.reward) << ',' << format_exact(r.outcome.final_opening_m) << ','
          << image_file_name(r.image_before_id) << ',' << image_file_name(r.image_after_id) << '\n';
    ++summary.actions;
  }
  try {
    write_file_atomically(directory / "index.csv", index.str());
  } catch (const std::runtime_error& e) {
    throw std::runtime_error("export '" + out_dir + "': " + e.what());
  }
  return summary;
}

}  // namespace pickahead
