// pickahead experiment box-and-blocks: Table I of the paper with the ablations of picking without
// looking. Every row is one `pickahead run ... --json` in a child process (two at a time on 2 cores); its
// JSON line is kept in OUT/rows/ROW.json, so a stopped run resumes with the rows that are missing.

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <regex>
#include <sstream>

#include "command.hpp"
#include "options.hpp"
#include "pickahead/core/atomic_file.hpp"
#include "pickahead/core/progress.hpp"
#include "pickahead/experiments/box_and_blocks.hpp"
#include "pickahead/experiments/table_one.hpp"
#include "pickahead/stats/summary.hpp"
#include "pickahead/report/report.hpp"
#include "subprocess.hpp"

namespace pickahead::cli {

namespace {

struct BoxAndBlocksOptions {
  std::string out = "runs/box-and-blocks";
  // --model (single's and the ablations'), --transition (the prediction rows'), --prediction-config (of every
  // row that predicts), --policy-config (of every learned row); and in the same group the others' models.
  ModelOptions models;
  std::string multiple_manipulation = default_multiple_manipulation_model;
  std::string pix2pix = default_pix2pix_model, vae = default_vae_model;
  std::string rows_regex;  // only the rows whose name matches
  std::string objects = "blocks";
  int count = 40;
  double duration_s = 120.0;
  std::uint64_t seed = 1000;
  int episodes = 10;
  int jobs = 2;
  bool json = false;
};

std::vector<std::string> row_arguments(const TableOneRow& row, const BoxAndBlocksOptions& o) {
  std::vector<std::string> arguments = {"run"};
  const std::vector<std::string> words =
      table_one_run_words(row, {o.models.manipulation, o.multiple_manipulation, o.models.transition, o.pix2pix, o.vae});
  for (const std::string& word : words) {
    // Each row that predicts reads the prediction config, each learned row the policy config.
    if (word == "--transition") arguments.insert(arguments.end(), {"--prediction-config", o.models.prediction_config});
    if (word == "--model" && !o.models.policy_config.empty()) {
      arguments.insert(arguments.end(), {"--policy-config", o.models.policy_config});
    }
    arguments.push_back(word);
  }
  std::ostringstream duration;
  duration << o.duration_s;  // 120, not 120.000000
  for (const std::string& a : {std::string("--objects"), o.objects, std::string("--count"), std::to_string(o.count),
                               std::string("--duration"), duration.str(), std::string("--seed"),
                               std::to_string(o.seed), std::string("--repeat"), std::to_string(o.episodes),
                               std::string("--json")}) {
    arguments.push_back(a);
  }
  return arguments;
}

std::string joined(const std::vector<std::string>& words) {
  std::string out = "pickahead";
  for (const std::string& w : words) out += " " + w;
  return out;
}

// The last line of a finished row's stdout, as JSON; nothing when the row has not finished.
std::optional<nlohmann::json> finished_row(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) return std::nullopt;
  std::string line, last;
  while (std::getline(in, line)) {
    if (!line.empty()) last = line;
  }
  if (last.empty()) return std::nullopt;
  return nlohmann::json::parse(last);
}

// A row's episodes: `run --json` prints one episode's fields, or their aggregates with the episodes in "runs".
nlohmann::json episodes_of(const nlohmann::json& row) {
  return row.contains("runs") ? row["runs"] : nlohmann::json::array({row});
}

std::vector<double> pph_by_seed(const nlohmann::json& row, std::vector<std::uint64_t>& seeds) {
  std::vector<double> pph;
  for (const auto& run : episodes_of(row)) {
    seeds.push_back(run.at("seed").get<std::uint64_t>());
    pph.push_back(run.at("pph").get<double>());
  }
  return pph;
}

// The rows' summaries, gains and paper figures as the result of the experiment.
nlohmann::json table_json(const std::vector<const TableOneRow*>& rows, const std::map<std::string, nlohmann::json>& done,
                          const BoxAndBlocksOptions& o) {
  nlohmann::json out = nlohmann::json::array();
  for (const TableOneRow* row : rows) {
    const auto it = done.find(row->name);
    if (it == done.end()) continue;
    nlohmann::json summary = it->second;
    nlohmann::json j = {{"name", row->name},
                        {"label", row->label},
                        {"group", row->ablation ? "ablation" : "table"},
                        {"command", joined(row_arguments(*row, o))}};
    const auto against = done.find(row->against);
    if (*row->against && against != done.end()) {
      std::vector<std::uint64_t> seeds, against_seeds;
      const std::vector<double> pph = pph_by_seed(summary, seeds), base = pph_by_seed(against->second, against_seeds);
      if (seeds != against_seeds) {
        throw std::runtime_error(std::string("box-and-blocks: rows ") + row->name + " and " + row->against +
                                 " ran on different seeds (remove one of their rows/*.json to run it again)");
      }
      nlohmann::json gain = to_json(stats::paired_difference(base, pph));
      gain["against"] = row->against;
      gain["images_saved"] = against->second.value("images", 0.0) - summary.value("images", 0.0);  // per episode
      j["gain"] = gain;
    }
    if (row->paper) {
      const PaperFigure& p = *row->paper;
      j["paper"] = {{"grasp_rate", p.grasp_rate}, {"pph", p.pph}};
      if (p.grasp_rate_stderr > 0) j["paper"]["grasp_rate_stderr"] = p.grasp_rate_stderr;
      if (p.pph_stderr > 0) j["paper"]["pph_stderr"] = p.pph_stderr;
    }
    j["summary"] = std::move(summary);
    out.push_back(std::move(j));
  }
  return out;
}

void print_table(const nlohmann::json& rows) {
  std::printf("| row | grasp rate %% | picks | images | blind grasps | PPH | lost | paired PPH gain (95 %% CI) | images saved "
              "| paper |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  for (const auto& row : rows) {
    const auto& s = row.at("summary");
    std::string gain, saved, paper;
    if (row.contains("gain")) {
      const auto& g = row["gain"];
      char buffer[96];
      std::snprintf(buffer, sizeof buffer, "%+.0f ± %.0f [%+.0f, %+.0f] vs %s", g["mean"].get<double>(),
                    g["stderr"].get<double>(), g["ci95"][0].get<double>(), g["ci95"][1].get<double>(),
                    g["against"].get<std::string>().c_str());
      gain = buffer;
      std::snprintf(buffer, sizeof buffer, "%.1f", g.value("images_saved", 0.0));
      saved = buffer;
    }
    if (row.contains("paper")) {
      paper = std::to_string(static_cast<int>(100 * row["paper"]["grasp_rate"].get<double>() + 0.5)) + " % / " +
              std::to_string(static_cast<int>(row["paper"]["pph"].get<double>()));
    }
    std::printf("| %s | %.1f ± %.1f | %.1f ± %.1f | %.1f | %.1f | %.0f ± %.0f | %d | %s | %s | %s |\n",
                row["label"].get<std::string>().c_str(), 100 * s.value("grasp_rate", 0.0),
                100 * s.value("grasp_rate_stderr", 0.0), s.value("picks", 0.0), s.value("picks_stderr", 0.0),
                s.value("images", 0.0), s.value("blind_grasps", 0.0), s.value("pph", 0.0), s.value("pph_stderr", 0.0),
                s.value("objects_lost", 0), gain.c_str(), saved.c_str(), paper.c_str());
  }
}

int box_and_blocks_command(const BoxAndBlocksOptions& o, const Invocation& invocation) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<const TableOneRow*> rows;
  const std::regex only(o.rows_regex.empty() ? ".*" : o.rows_regex);
  for (const TableOneRow& row : table_one_rows()) {
    if (std::regex_search(row.name, only)) rows.push_back(&row);
  }
  if (rows.empty()) throw CLI::ValidationError("--rows", "no row matches '" + o.rows_regex + "'");
  const std::filesystem::path out(o.out), row_folder = out / "rows";
  std::filesystem::create_directories(row_folder);

  std::map<std::string, nlohmann::json> done;
  std::vector<const TableOneRow*> to_run;
  for (const TableOneRow* row : rows) {
    const auto file = row_folder / (std::string(row->name) + ".json");
    if (auto j = finished_row(file)) {
      std::vector<std::uint64_t> seeds, expected;
      pph_by_seed(*j, seeds);
      for (int e = 0; e < o.episodes; ++e) expected.push_back(o.seed + static_cast<std::uint64_t>(e));
      if (seeds != expected || j->value("objects", std::string()) != o.objects) {
        throw std::runtime_error("box-and-blocks: " + file.string() + " holds another setting (seeds or objects) than "
                                 "this run asks for: give another --out, or remove the file to run the row again");
      }
      done[row->name] = std::move(*j);
    } else {
      to_run.push_back(row);
    }
  }
  std::fprintf(stderr, "box-and-blocks: %zu rows (%zu done before), %d episodes each from seed %llu, %d at a time; "
                       "logs in %s\n",
               rows.size(), rows.size() - to_run.size(), o.episodes, static_cast<unsigned long long>(o.seed), o.jobs,
               row_folder.string().c_str());
  // One LibTorch thread per child when several share the cores.
  const std::vector<std::pair<std::string, std::string>> environment =
      o.jobs > 1 ? std::vector<std::pair<std::string, std::string>>{{"PICKAHEAD_TORCH_THREADS", "1"}}
                 : std::vector<std::pair<std::string, std::string>>{};
  std::map<pid_t, const TableOneRow*> running;
  std::size_t next = 0, finished = 0;
  std::vector<std::string> failures;
  ProgressReporter progress({"rows", static_cast<long long>(to_run.size()), 0, stderr_is_terminal()});
  while (next < to_run.size() || !running.empty()) {
    while (next < to_run.size() && static_cast<int>(running.size()) < o.jobs) {
      const TableOneRow* row = to_run[next++];
      const auto base = row_folder / row->name;
      running[start_child(own_executable(), row_arguments(*row, o), base.string() + ".json.partial",
                          base.string() + ".log", environment)] = row;
    }
    const auto [pid, code] = wait_for_child();
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    const TableOneRow* row = it->second;
    running.erase(it);
    ++finished;
    const auto base = row_folder / row->name;
    std::string line;
    std::optional<nlohmann::json> result;
    if (code == 0) result = finished_row(base.string() + ".json.partial");
    if (result) {
      write_file_atomically(base.string() + ".json", result->dump() + "\n");
      std::filesystem::remove(base.string() + ".json.partial");
      done[row->name] = *result;
      char buffer[128];
      std::snprintf(buffer, sizeof buffer, "%s: %.0f ± %.0f PPH, %.1f %%", row->name, result->value("pph", 0.0),
                    result->value("pph_stderr", 0.0), 100 * result->value("grasp_rate", 0.0));
      line = buffer;
    } else {
      failures.push_back(std::string(row->name) + " (exit " + std::to_string(code) + ", see " + base.string() + ".log)");
      line = std::string(row->name) + " FAILED";
    }
    progress.update(static_cast<long long>(finished), line);
  }

  const nlohmann::json table = table_json(rows, done, o);
  print_table(table);
  nlohmann::json result = {{"objects", o.objects},
                           {"count", o.count},
                           {"duration_s", o.duration_s},
                           {"seed", o.seed},
                           {"episodes", o.episodes},
                           {"models", {{"single", o.models.manipulation}, {"multiple", o.multiple_manipulation}, {"transition", o.models.transition}}},
                           {"rows", table}};
  stamp_experiment(result, "box-and-blocks", invocation.command_line, start);
  write_result_json(out, result);
  write_file_atomically(out / "pph.svg", box_and_blocks_pph_svg(result));
  std::printf("wrote %s (result.json, pph.svg; the rows' JSON lines and logs in rows/)\n", out.string().c_str());
  if (!failures.empty()) {
    std::string list;
    for (const std::string& f : failures) list += "\n  " + f;
    throw std::runtime_error("box-and-blocks: " + std::to_string(failures.size()) + " rows failed:" + list);
  }
  if (o.json) {
    for (auto& row : result["rows"]) row["summary"].erase("runs");  // the per-episode runs stay in rows/
    std::cout << result.dump() << std::endl;
  }
  return 0;
}

}  // namespace

void add_box_and_blocks_experiment(CLI::App& experiment, Commands& commands) {
  auto o = std::make_shared<BoxAndBlocksOptions>();
  auto* cmd = experiment.add_subcommand(
      "box-and-blocks", "Table I: Box and Blocks with and without prediction, and the ablations (resumable)");
  cmd->add_option("--out", o->out, "folder for result.json, pph.svg and rows/ (resumes from rows/)")->capture_default_str();
  ModelOptionSet models;
  models.prediction_config = true;
  models.alpha = models.samples = false;  // the rows set them (e.g. the alpha ablations)
  o->models.add_to(*cmd, models);
  CLI::App& group = *cmd->get_option_group("Models and prediction");
  group.add_option("--multiple-model", o->multiple_manipulation, "M of `multiple`")->check(CLI::ExistingFile)->capture_default_str();
  group.add_option("--pix2pix", o->pix2pix, "T of the Pix2Pix ablation")->check(CLI::ExistingFile)->capture_default_str();
  group.add_option("--vae", o->vae, "T of the VAE ablation")->check(CLI::ExistingFile)->capture_default_str();
  cmd->add_option("--rows", o->rows_regex, "only the rows whose name matches this regular expression");
  cmd->add_option("--objects", o->objects, "object set")->capture_default_str();
  cmd->add_option("--count", o->count, "objects in the first bin")->check(CLI::Range(1, 200))->capture_default_str();
  cmd->add_option("--duration", o->duration_s, "robot time per episode (s)")->check(CLI::Range(1.0, 1e6))->capture_default_str();
  cmd->add_option("--seed", o->seed, "first seed (fresh seeds: 1000 and up)")->capture_default_str();
  cmd->add_option("--episodes", o->episodes, "episodes per row (seeds seed, seed+1, ...)")->check(CLI::Range(1, 100000))->capture_default_str();
  cmd->add_option("--jobs", o->jobs, "rows at a time (child processes)")->check(CLI::Range(1, 64))->capture_default_str();
  add_json_flag(*cmd, o->json);
  commands.push_back({cmd, [o](const Invocation& invocation) { return box_and_blocks_command(*o, invocation); }});
}

}  // namespace pickahead::cli
