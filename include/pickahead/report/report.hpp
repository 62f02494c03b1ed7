#pragma once
// The report: one static, self-contained HTML page (no network; pictures embedded as data URIs) over the
// folders that the experiments wrote with --out. Each such folder holds result.json, whose "experiment"
// names what it is (e.g. "box-and-blocks", "grasp-rate-vs-step"), and the experiment's pictures (.svg,
// .png). Known experiments get their tables and plots; any other folder gets a generic section (its
// numbers and pictures), so a new experiment shows up before it has a section of its own.

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace pickahead {

// One experiment's folder.
struct ExperimentOutput {
  std::string name;  // result.json's "experiment", else the folder's name
  std::filesystem::path folder;
  nlohmann::json result;
  std::vector<std::filesystem::path> pictures;  // the folder's .svg and .png files, by name
};

// The experiment folders under `dir`: `dir` itself when it holds result.json, and every direct
// subfolder that does, sorted by the report's order (the paper's experiments first, then by name).
// Throws std::runtime_error naming the file for a result.json that is not a JSON object, and for a
// `dir` that does not exist.
std::vector<ExperimentOutput> read_experiment_outputs(const std::filesystem::path& dir);

struct ReportContext {
  std::string title = "pickahead: results in simulation";
  nlohmann::json provenance;  // of the report itself (provenance.hpp): commit, machine, time
};

// The page. Every picture is an <img> with a data URI; an inline script marks <body> with
// data-images="LOADED/TOTAL" once the page has loaded (the browser test reads it).
std::string render_report_html(const std::vector<ExperimentOutput>& outputs, const ReportContext& context);

// The PPH bars of a box-and-blocks result (rows with their standard errors, the paper's figures as ticks).
// The experiment writes them as pph.svg; the report draws them itself for a folder without that file.
std::string box_and_blocks_pph_svg(const nlohmann::json& result);

// Writes `out`/index.html (creating `out`) and returns its path.
std::filesystem::path write_report(const std::vector<ExperimentOutput>& outputs, const ReportContext& context,
                                   const std::filesystem::path& out);

}  // namespace pickahead
