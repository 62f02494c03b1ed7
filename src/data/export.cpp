#include "pickahead/data/export.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <stdexcept>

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

  // The index goes to a temporary name first and is renamed at the end, so that index.csv never names
  // files that were not written (rename within a directory is atomic).
  const fs::path index_path = directory / "index.csv";
  const fs::path partial_path = directory / "index.csv.partial";
  {
    std::ofstream out(partial_path, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("export '" + partial_path.string() + "': cannot open for writing");
    out << "action_id,episode_id,step,x_m,y_m,z_m,a_rad,primitive,reward,final_opening_m,image_before,image_after\n";
    for (const ActionRecord& r : actions) {
      const Pose& pose = r.action.pose;
      out << r.id << ',' << r.episode_id << ',' << r.step << ',' << format_exact(pose.x) << ','
          << format_exact(pose.y) << ',' << format_exact(pose.z) << ',' << format_exact(pose.a) << ','
          << to_string(r.action.primitive) << ',' << format_exact(r.outcome.reward) << ','
          << format_exact(r.outcome.final_opening_m) << ',' << image_file_name(r.image_before_id) << ','
          << image_file_name(r.image_after_id) << '\n';
      ++summary.actions;
    }
    out.flush();
    if (!out) throw std::runtime_error("export '" + partial_path.string() + "': write failed");
  }
  fs::rename(partial_path, index_path, error);
  if (error) {
    throw std::runtime_error("export '" + index_path.string() + "': cannot rename from " + partial_path.string() +
                             " (" + error.message() + ")");
  }
  return summary;
}

}  // namespace pickahead
