// pickahead dataset info | curve | export: look into a dataset.

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "command.hpp"
#include "options.hpp"
#include "pickahead/data/dataset.hpp"
#include "pickahead/data/export.hpp"
#include "pickahead/experiments/learning_curve.hpp"
#include "pickahead/core/atomic_file.hpp"

namespace pickahead::cli {

namespace {

struct InfoOptions {
  std::string db;
  bool json = false;
};

int dataset_info(const InfoOptions& o) {
  const Dataset dataset = Dataset::open(o.db, OpenMode::read_only);
  const DatasetStats stats = dataset.stats();
  std::printf("%s: %lld episodes, %lld actions, %lld images, %.1f MB on disk\n", dataset.path().c_str(),
              static_cast<long long>(stats.episodes), static_cast<long long>(stats.actions),
              static_cast<long long>(stats.images), stats.size_on_disk_bytes() / 1e6);
  std::printf("%-10s %9s %8s %12s\n", "primitive", "attempts", "refused", "mean reward");
  nlohmann::json per = nlohmann::json::object();
  for (int i = 0; i < primitive_count; ++i) {
    const auto& p = stats.per_primitive[static_cast<std::size_t>(i)];
    const std::string name(to_string(primitive_from_index(i)));
    std::printf("%-10s %9lld %8lld %12.3f\n", name.c_str(), static_cast<long long>(p.attempts),
                static_cast<long long>(p.refused), p.mean_reward);
    per[name] = {{"attempts", p.attempts}, {"refused", p.refused}, {"mean_reward", p.mean_reward}};
  }
  // Models that trainers published for collectors (train manipulation --follow).
  const std::vector<PublishedModel> models = dataset.published_models();
  nlohmann::json published = nlohmann::json::array();
  for (const PublishedModel& m : models) {
    published.push_back({{"id", m.id}, {"name", m.name}, {"trained_on_actions", m.trained_on_actions},
                         {"created_at", m.created_at}});
  }
  if (!models.empty()) {
    std::printf("%zu published models, the newest #%lld (%s, trained on %lld actions, %s)\n", models.size(),
                static_cast<long long>(models.back().id), models.back().name.c_str(),
                static_cast<long long>(models.back().trained_on_actions), models.back().created_at.c_str());
  }
  if (o.json) {
    std::cout << nlohmann::json{{"episodes", stats.episodes}, {"actions", stats.actions}, {"images", stats.images},
                                {"size_on_disk_bytes", stats.size_on_disk_bytes()}, {"per_primitive", per},
                                {"published_models", published}}
                     .dump()
              << std::endl;
  }
  return 0;
}

struct CurveOptions {
  std::string db, out, out_dir;
  int block = 500;
  bool json = false;
};

int dataset_curve(const CurveOptions& o, const Invocation& invocation) {
  const auto curve = learning_curve(Dataset::open(o.db, OpenMode::read_only), o.block);
  std::printf("%9s %7s %10s %13s %17s %8s\n", "actions", "grasps", "grasp rate", "greedy grasps", "greedy grasp rate",
              "epsilon");
  for (const auto& p : curve) {
    std::printf("%9lld %7d %9.1f%% %13d %16.1f%% %8.2f\n", static_cast<long long>(p.actions_end), p.grasps,
                p.grasps ? 100.0 * p.successes / p.grasps : 0.0, p.greedy_grasps,
                p.greedy_grasps ? 100.0 * p.greedy_successes / p.greedy_grasps : 0.0, p.mean_epsilon);
  }
  const std::string svg = learning_curve_svg(curve, "Self-supervised collection: " + o.db);
  if (!o.out.empty()) {
    write_file_atomically(o.out, svg);
    std::printf("wrote %s\n", o.out.c_str());
  }
  nlohmann::json result = {{"points", learning_curve_json(curve)}};
  if (!o.out_dir.empty()) {  // for the report: the experiment "learning-curve"
    std::filesystem::create_directories(o.out_dir);
    write_file_atomically(std::filesystem::path(o.out_dir) / "learning-curve.svg", svg);
    nlohmann::json j = result;
    j["db"] = o.db;
    j["block_actions"] = o.block;
    stamp_experiment(j, "learning-curve", invocation.command_line, std::nullopt);
    write_result_json(o.out_dir, j);
    std::printf("wrote learning-curve.svg and result.json in %s\n", o.out_dir.c_str());
  }
  if (o.json) std::cout << result.dump() << std::endl;
  return 0;
}

struct ExportOptions {
  std::string db, out;
};

int dataset_export(const ExportOptions& o) {
  const auto summary = export_dataset(Dataset::open(o.db, OpenMode::read_only), o.out);
  std::printf("exported %lld actions and %lld images to %s\n", static_cast<long long>(summary.actions),
              static_cast<long long>(summary.images), o.out.c_str());
  return 0;
}

}  // namespace

void add_dataset_commands(CLI::App& app, Commands& commands) {
  auto* dataset = app.add_subcommand("dataset", "inspect or export a dataset");
  dataset->require_subcommand(1);

  auto info = std::make_shared<InfoOptions>();
  auto* info_cmd = dataset->add_subcommand("info", "counts, reward rate per primitive, size on disk");
  info_cmd->add_option("db", info->db, "dataset: a SQLite file or postgresql://...")->required()->check(existing_dataset());
  add_json_flag(*info_cmd, info->json);
  commands.push_back({info_cmd, [info](const Invocation&) { return dataset_info(*info); }});

  auto curve = std::make_shared<CurveOptions>();
  auto* curve_cmd = dataset->add_subcommand("curve", "learning curve of a collection: grasp rate per block (SVG)");
  curve_cmd->add_option("db", curve->db, "dataset: a SQLite file or postgresql://...")->required()->check(existing_dataset());
  curve_cmd->add_option("--out", curve->out, "SVG file to write");
  curve_cmd->add_option("--out-dir", curve->out_dir, "folder for learning-curve.svg and result.json (for the report)");
  curve_cmd->add_option("--block", curve->block, "actions per point")->check(CLI::Range(1, 10000000))->capture_default_str();
  add_json_flag(*curve_cmd, curve->json);
  commands.push_back({curve_cmd, [curve](const Invocation& invocation) { return dataset_curve(*curve, invocation); }});

  auto out = std::make_shared<ExportOptions>();
  auto* export_cmd = dataset->add_subcommand("export", "images as 16-bit PNG and an index.csv");
  export_cmd->add_option("db", out->db, "dataset: a SQLite file or postgresql://...")->required()->check(existing_dataset());
  export_cmd->add_option("--out", out->out, "output folder")->required();
  commands.push_back({export_cmd, [out](const Invocation&) { return dataset_export(*out); }});
}

}  // namespace pickahead::cli
