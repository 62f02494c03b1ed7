#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "data_test_util.hpp"
#include "pickahead/data/dataset.hpp"
#include "pickahead/data/export.hpp"
#include "pickahead/image/png_io.hpp"

namespace pickahead {
namespace {

namespace fs = std::filesystem;
using test::DataTest;
using test::make_bin_image;
using test::make_episode_info;
using test::make_record;

class Export : public DataTest {};

std::vector<std::vector<std::string>> read_csv(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> fields;
    std::stringstream stream(line);
    std::string field;
    while (std::getline(stream, field, ',')) fields.push_back(field);
    rows.push_back(fields);
  }
  return rows;
}

// Three actions in one episode (chained images: four distinct ones) and one in another.
void fill(Dataset& dataset) {
  const std::int64_t e1 = dataset.begin_episode(make_episode_info());
  const std::int64_t e2 = dataset.begin_episode(make_episode_info());
  ActionRecord first = make_record(e1, 0, Primitive::grasp_070, 1.0);
  first.action.pose = {0.125, -0.25, 0.0175, 0.5};
  first.outcome.final_opening_m = 0.0315;
  std::int64_t last = dataset.record_action(first, make_bin_image(1), make_bin_image(2)).image_after_id;
  last = dataset.record_action(make_record(e1, 1, Primitive::shift_x, 0.25), last, make_bin_image(3)).image_after_id;
  dataset.record_action(make_record(e1, 2, Primitive::grasp_025, 0.0), last, make_bin_image(4));
  dataset.record_action(make_record(e2, 0, Primitive::shift_x, 0.5), make_bin_image(5), make_bin_image(6));
}

TEST_F(Export, WritesOneCsvRowPerActionAndPngsThatReadBack) {
  Dataset dataset = Dataset::open(path("export.db"), OpenMode::create_or_open);
  fill(dataset);
  const fs::path out = directory() / "out" / "nested";  // created by the export
  const ExportSummary summary = export_dataset(dataset, out.string());
  EXPECT_EQ(summary.actions, 4);
  EXPECT_EQ(summary.images, 6) << "shared images are written once";

  const auto rows = read_csv((out / "index.csv").string());
  ASSERT_EQ(rows.size(), 5u);  // header + 4 actions
  EXPECT_EQ(rows[0], (std::vector<std::string>{"action_id", "episode_id", "step", "x_m", "y_m", "z_m", "a_rad",
                                                "primitive", "reward", "final_opening_m", "image_before",
                                                "image_after"}));
  EXPECT_EQ(rows[1], (std::vector<std::string>{"1", "1", "0", "0.125", "-0.25", "0.0175", "0.5", "grasp_070", "1",
                                                "0.0315", "image_000001.png", "image_000002.png"}));
  EXPECT_EQ(rows[2][7], "shift_x");
  EXPECT_EQ(rows[2][8], "0.25");
  EXPECT_EQ(rows[2][10], rows[1][11]) << "the after image of step 0 is the before image of step 1";
  EXPECT_EQ(rows[4][1], "2");

  const std::vector<ActionRecord> actions = dataset.actions();
  for (std::size_t k = 0; k < actions.size(); ++k) {
    const std::vector<std::string>& row = rows[k + 1];
    ASSERT_EQ(row.size(), 12u);
    EXPECT_EQ(row[0], std::to_string(actions[k].id));
    const std::pair<std::string, std::int64_t> files[] = {{row[10], actions[k].image_before_id},
                                                           {row[11], actions[k].image_after_id}};
    for (const auto& [name, id] : files) {
      const OrthographicImage exported = read_depth_png((out / name).string());
      const OrthographicImage stored = dataset.load_image(id);
      EXPECT_EQ(exported.to_u16(), stored.to_u16()) << name;
      EXPECT_EQ(exported.camera().x, stored.camera().x) << name;
      EXPECT_EQ(exported.pixel_density(), stored.pixel_density()) << name;
    }
  }
  for (const auto& entry : fs::directory_iterator(out)) {  // the atomic writes' temporaries are gone
    EXPECT_EQ(entry.path().filename().string().find(".tmp."), std::string::npos) << entry.path();
  }
}

TEST_F(Export, FilterSelectsActionsAndOnlyTheirImages) {
  Dataset dataset = Dataset::open(path("filtered.db"), OpenMode::create_or_open);
  fill(dataset);
  const fs::path out = directory() / "shifts";
  const ExportSummary summary = export_dataset(dataset, out.string(), {.filter = {.primitive = Primitive::shift_x}});
  EXPECT_EQ(summary.actions, 2);
  EXPECT_EQ(summary.images, 4);
  EXPECT_EQ(read_csv((out / "index.csv").string()).size(), 3u);
  int png_files = 0;
  for (const auto& entry : fs::directory_iterator(out)) png_files += entry.path().extension() == ".png" ? 1 : 0;
  EXPECT_EQ(png_files, 4);
}

TEST_F(Export, EmptyDatasetGivesHeaderOnly) {
  const Dataset dataset = Dataset::open(path("empty.db"), OpenMode::create_or_open);
  const fs::path out = directory() / "empty";
  EXPECT_EQ(export_dataset(dataset, out.string()).actions, 0);
  EXPECT_EQ(read_csv((out / "index.csv").string()).size(), 1u);
}

TEST_F(Export, UnwritableDirectoryNamesThePath) {
  const Dataset dataset = Dataset::open(path("unwritable.db"), OpenMode::create_or_open);
  const std::string blocker = path("a_file");
  { std::ofstream touch(blocker); }
  const std::string out = blocker + "/sub";  // a directory below a regular file cannot exist
  const std::string message = test::runtime_error_message([&] { export_dataset(dataset, out); });
  EXPECT_NE(message.find(out), std::string::npos) << message;
}

}  // namespace
}  // namespace pickahead
