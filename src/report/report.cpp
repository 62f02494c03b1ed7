#include "pickahead/report/report.hpp"

#include <algorithm>
#include <fstream>
#include <map>
#include <stdexcept>

#include "html.hpp"
#include "pickahead/core/atomic_file.hpp"
#include "pickahead/experiments/registry.hpp"
#include "pickahead/plot/plot.hpp"

namespace pickahead {

namespace {

using report::cell_text;
using report::fixed;
using report::number_at;
using report::Page;
using report::with_error;
using nlohmann::json;

// How an experiment's section is drawn; its title, text and order come from the registry
// (experiments/registry.hpp).
struct SectionKind {
  const char* name;
  void (*render)(const ExperimentOutput&, Page&);
};

std::string pictures_caption(const std::filesystem::path& picture) { return picture.filename().string(); }

void pictures(const ExperimentOutput& o, Page& page) {
  const json captions = o.result.value("pictures", json::object());
  for (const auto& picture : o.pictures) {
    const std::string file = picture.filename().string();
    const std::string caption = captions.contains(file) && captions[file].is_string() ? captions[file].get<std::string>()
                                                                                      : pictures_caption(picture);
    page.figure(report::data_uri_of_file(picture), caption, file);
  }
}

// The number at `key`, or 0 where there is none (a missing field, or null for a non-finite value).
double num(const json& object, const std::string& key) { return number_at(object, key).value_or(0.0); }

std::string gain_text(const json& gain) {
  if (!gain.is_object()) return "";
  std::string text = (num(gain, "mean") >= 0 ? "+" : "") + fixed(num(gain, "mean"), 0) + " ± " +
                     fixed(num(gain, "stderr"), 0);
  if (gain.contains("ci95") && gain["ci95"].is_array() && gain["ci95"].size() == 2 && gain["ci95"][0].is_number() &&
      gain["ci95"][1].is_number()) {
    text += " [" + fixed(gain["ci95"][0].get<double>(), 0) + ", " + fixed(gain["ci95"][1].get<double>(), 0) + "]";
  }
  return escape_xml(text);
}

// Table I: one table of the main rows beside the paper's, one of the ablations, and the PPH bars.
void box_and_blocks(const ExperimentOutput& o, Page& page) {
  const json rows = o.result.value("rows", json::array());
  std::vector<std::vector<std::string>> main_rows, ablation_rows;
  for (const json& row : rows) {
    const json s = row.value("summary", json::object());
    const json paper = row.value("paper", json::object());
    const std::string label = row.value("label", row.value("name", std::string("?")));
    std::vector<std::string> cells = {escape_xml(label),
                                      with_error(s, "grasp_rate", 100.0, 1),
                                      with_error(s, "picks", 1.0, 1),
                                      with_error(s, "images", 1.0, 1),
                                      with_error(s, "blind_grasps", 1.0, 1),
                                      "<b>" + with_error(s, "pph", 1.0, 0) + "</b>",
                                      s.contains("objects_lost") ? cell_text(s["objects_lost"]) : "–",
                                      gain_text(row.value("gain", json())),
                                      number_at(row.value("gain", json::object()), "images_saved")
                                          ? fixed(num(row["gain"], "images_saved"), 1)
                                          : ""};
    const bool ablation = row.value("group", std::string("table")) == "ablation";
    if (!ablation) {
      std::string paper_text = "–";
      if (paper.is_object() && !paper.empty()) paper_text = with_error(paper, "grasp_rate", 100.0, 0) + " % / " + with_error(paper, "pph", 1.0, 0);
      cells.push_back(paper_text);
    }
    (ablation ? ablation_rows : main_rows).push_back(cells);
  }
  const std::string setting = cell_text(o.result.value("count", json())) + " " + cell_text(o.result.value("objects", json())) +
                              ", " + cell_text(o.result.value("duration_s", json())) + " s of robot time, " +
                              cell_text(o.result.value("episodes", json())) + " episodes from seed " +
                              cell_text(o.result.value("seed", json()));
  page.paragraph("Setting: " + setting + ". Mean ± standard error over the episodes; gains are paired, same-seed "
                 "differences with their 95 % confidence interval (Student's t).");
  const std::vector<std::string> header = {"row", "grasp rate %", "picks", "images", "blind grasps", "PPH",
                                           "objects lost", "paired PPH gain [95 % CI]", "images saved"};
  std::vector<std::string> main_header = header;
  main_header.push_back("paper (rate / PPH)");
  page.table(main_header, main_rows, "Table I (simulation)");
  if (!ablation_rows.empty()) page.table(header, ablation_rows, "Ablations (gain against the row each names)");
  const bool has_bars = std::any_of(o.pictures.begin(), o.pictures.end(), [](const auto& p) { return p.filename() == "pph.svg"; });
  if (!has_bars && !rows.empty()) {
    page.figure(report::data_uri_of_svg(box_and_blocks_pph_svg(o.result)), "PPH of every row; black ticks: the paper's figure",
                "PPH bars");
  }
  pictures(o, page);
}

// A reliability diagram of reward estimates: the success rate per bin of the estimate against the diagonal.
std::string reliability_svg(const json& table, const std::string& title) {
  ErrorBarSeries diagonal{"perfect calibration", {0.0, 1.0}, {0.0, 1.0}, {}, "#999999"};
  diagonal.markers = false;
  diagonal.line = true;
  diagonal.dashed = true;
  ErrorBarSeries points{"success rate per bin", {}, {}, {}, "#c0392b"};
  points.line = true;
  for (const json& bin : table.value("bins", json::array())) {
    if (static_cast<int>(num(bin, "count")) == 0) continue;
    points.x.push_back(num(bin, "mean_estimate"));
    points.y.push_back(num(bin, "success_rate"));
  }
  DualAxisPlotOptions options;
  options.title = title + " (ECE " + fixed(num(table, "ece"), 3) + ", " + cell_text(table.value("count", json())) +
                  " grasps)";
  options.x_label = "estimated reward";
  options.y_label = "grasp success rate";
  options.legend_x_fraction = 0.05;
  options.width_px = 480;
  options.height_px = 400;
  return dual_axis_plot_svg({diagonal, points}, options);
}

// Reliability diagrams of the tables in `calibration` that exist, side by side.
void reliability_figures(const json& calibration, const std::vector<std::pair<std::string, std::string>>& tables,
                         Page& page) {
  page.raw("<div class=\"row\">\n");
  for (const auto& [key, title] : tables) {
    if (!calibration.contains(key) || !calibration[key].is_object()) continue;
    page.figure(report::data_uri_of_svg(reliability_svg(calibration[key], title)), "reliability: " + title, key);
  }
  page.raw("</div>\n");
}

// Fig. 7: the grasp rate and sigma_a^2 over the prediction step, t* and sigma_image^2.
void grasp_rate_vs_step(const ExperimentOutput& o, Page& page) {
  const json& r = o.result;
  const json analysis = r.contains("analysis") && r["analysis"].is_object() ? r["analysis"] : r;
  page.paragraph_html("t* = <b>" + fixed(num(analysis, "t_star"), 2) + "</b> (eq. 9), σ<sub>image</sub>² = <b>" +
                      escape_xml(cell_text(analysis.value("sigma_image2", json()))) + "</b>, " +
                      escape_xml(cell_text(analysis.value("attempts", json()))) + " grasp attempts, grasp rate " +
                      fixed(100 * num(analysis, "grasp_rate"), 1) + " %.");
  std::vector<std::vector<std::string>> rows;
  for (const json& s : analysis.value("steps", json::array())) {
    rows.push_back({cell_text(s.value("step", json())), cell_text(s.value("attempts", json())),
                    with_error(s, "grasp_rate", 100.0, 1), with_error(s, "sigma_a2_mean", 1e5, 2)});
  }
  page.table({"step t", "attempts", "grasp rate %", "σ_a² (1e-5)"}, rows, "By prediction step (Fig. 7)");
  pictures(o, page);
  if (analysis.contains("calibration")) {
    reliability_figures(analysis["calibration"],
                        {{"psi_predicted", "ψ on predicted states"}, {"lower_bound_predicted", "ψ − α σ_a on predicted states"}},
                        page);
  }
}

// The held-out transition table (and the Fig. 5 grid among the pictures).
void transition(const ExperimentOutput& o, Page& page) {
  const json models = o.result.value("models", json::object());
  std::vector<std::vector<std::string>> rows;
  for (const auto& [name, m] : models.items()) {
    rows.push_back({escape_xml(name), cell_text(m.value("l1_mm_changed", json())), cell_text(m.value("rmse_mm_changed", json())),
                    cell_text(m.value("l1_mm_window", json())), cell_text(m.value("within_1sigma", json())),
                    cell_text(m.value("within_2sigma", json())), cell_text(m.value("spearman_sigma_error", json())),
                    cell_text(m.value("nll", json())), cell_text(m.value("ms_per_prediction", json()))});
  }
  page.paragraph(cell_text(o.result.value("pairs", json())) + " held-out pairs; errors in mm on the changed pixels and "
                 "on the whole window; σ calibration as the share of errors within 1 and 2 σ.");
  page.table({"predictor", "L1 changed", "RMSE changed", "L1 window", "≤ 1σ", "≤ 2σ", "Spearman(σ, error)", "NLL",
              "ms / prediction"},
             rows, "Held-out transitions");
  pictures(o, page);
}

// The three-cubes planning experiment: actions to empty the bin per method, and their histogram.
void planning(const ExperimentOutput& o, Page& page) {
  std::vector<std::vector<std::string>> rows;
  std::vector<Bar> bars;
  const std::map<std::string, std::string> colors = {{"greedy", "#7f7f7f"}, {"planned", "#1f4e9a"}, {"simulator", "#2ca02c"}};
  for (const char* method : {"greedy", "planned", "simulator"}) {
    if (!o.result.contains(method) || !o.result[method].is_object()) continue;
    const json& m = o.result[method];
    rows.push_back({method, cell_text(m.value("episodes", json())), with_error(m, "success_rate", 100.0, 0),
                    with_error(m, "mean_actions", 1.0, 2), fixed(num(m, "plan_time_s"), 2)});
    const json counts = m.value("action_counts", json::object());
    for (const auto& [count, n] : counts.items()) {
      bars.push_back({std::string(method) + ": " + count + " actions", n.get<double>(), 0.0, std::nullopt, colors.at(method)});
    }
  }
  page.table({"method", "episodes", "emptied %", "actions", "plan time per decision (s)"}, rows,
             "Actions to empty the bin (fewer is better)");
  if (!bars.empty()) {
    BarChartOptions options;
    options.title = "Episodes by the number of actions they took";
    options.x_label = "episodes";
    page.figure(report::data_uri_of_svg(bar_chart_svg(bars, options)), "action-count histogram", "histogram");
  }
  pictures(o, page);
}

// sigma_a against the RMS error of psi (predicted against true state), per bin of sigma_a.
std::string sigma_reliability_svg(const json& sigma) {
  ErrorBarSeries diagonal{"calibrated (RMS error = RMS σ_a)", {}, {}, {}, "#999999"};
  diagonal.markers = false;
  diagonal.line = true;
  diagonal.dashed = true;
  ErrorBarSeries points{"RMS error of ψ per bin of σ_a", {}, {}, {}, "#1f4e9a"};
  points.line = true;
  double high = 1e-3;
  for (const json& bin : sigma.value("bins", json::array())) {
    points.x.push_back(num(bin, "rms_sigma_a"));
    points.y.push_back(num(bin, "rms_error"));
    high = std::max({high, points.x.back(), points.y.back()});
  }
  diagonal.x = {0.0, 1.1 * high};
  diagonal.y = {0.0, 1.1 * high};
  DualAxisPlotOptions options;
  options.title = "σ_a against the error of ψ (" + cell_text(sigma.value("count", json())) + " grasps on predicted states)";
  options.x_label = "RMS σ_a of the bin";
  options.y_label = "RMS (ψ predicted − ψ true)";
  options.x_max = options.y_max = options.y2_max = 1.1 * high;
  options.legend_x_fraction = 0.05;
  options.width_px = 560;
  options.height_px = 400;
  return dual_axis_plot_svg({diagonal, points}, options);
}

// Reliability of psi (ECE) and of sigma_a (against psi on the true state) at each prediction step.
void calibration(const ExperimentOutput& o, Page& page) {
  const json psi = o.result.value("calibration", json::object());
  std::vector<std::vector<std::string>> rows;
  for (const json& s : psi.value("by_step", json::array())) {
    rows.push_back({cell_text(s.value("step", json())), cell_text(s.value("attempts", json())),
                    fixed(100 * num(s, "grasp_rate"), 1), fixed(num(s, "estimated_reward_mean"), 3),
                    fixed(num(s, "lower_bound_mean"), 3), fixed(num(s, "ece_psi"), 3), fixed(num(s, "ece_lower_bound"), 3)});
  }
  if (!rows.empty()) {
    page.table({"step t", "attempts", "grasp rate %", "mean ψ", "mean ψ − α σ_a", "ECE ψ", "ECE ψ − α σ_a"}, rows,
               "Calibration of the estimated reward by prediction step");
  }
  reliability_figures(psi,
                      {{"psi", "ψ, all grasps"}, {"psi_predicted", "ψ on predicted states"},
                       {"lower_bound_predicted", "ψ − α σ_a on predicted states"}},
                      page);
  const json sigma = o.result.value("sigma_calibration", json::object());
  if (num(sigma, "count") > 0) {
    std::vector<std::vector<std::string>> sigma_rows;
    const auto add = [&](const std::string& name, const json& g) {
      sigma_rows.push_back({escape_xml(name), cell_text(g.value("count", json())), fixed(num(g, "rms_sigma_a"), 4),
                            fixed(num(g, "rms_error"), 4), fixed(num(g, "mean_abs_error"), 4),
                            fixed(num(g, "within_1sigma"), 3), fixed(num(g, "within_2sigma"), 3)});
    };
    add("all", sigma.value("all", json::object()));
    for (const json& g : sigma.value("by_step", json::array())) add("t = " + cell_text(g.value("step", json())), g);
    page.table({"grasps", "count", "RMS σ_a", "RMS error of ψ", "mean |error|", "≤ 1 σ_a (0.68)", "≤ 2 σ_a (0.95)"},
               sigma_rows, "σ_a against the error of ψ, ψ predicted − ψ on the true state (simulation)");
    page.figure(report::data_uri_of_svg(sigma_reliability_svg(sigma)), "reliability of σ_a", "sigma reliability");
  }
  pictures(o, page);
}

bool is_scalar(const json& v) { return v.is_number() || v.is_string() || v.is_boolean(); }

const std::vector<std::string> bookkeeping = {"experiment", "command", "provenance", "pictures", "runs", "records",
                                              "sequences", "episodes_detail"};
bool is_bookkeeping(const std::string& key) {
  return std::find(bookkeeping.begin(), bookkeeping.end(), key) != bookkeeping.end();
}

// A field as a cell: a real number with its standard error where there is one, anything else as it is.
std::string number_cell(const json& object, const std::string& key) {
  const json value = object.value(key, json());
  return value.is_number_float() ? with_error(object, key, 1.0, 3) : escape_xml(cell_text(value));
}

// Any result: its numbers (one level of nesting flattened), its lists of objects as tables, its pictures.
void generic(const ExperimentOutput& o, Page& page) {
  std::vector<std::vector<std::string>> numbers;
  std::vector<std::pair<std::string, json>> tables;
  for (const auto& [key, value] : o.result.items()) {
    if (is_bookkeeping(key) || key.ends_with("_stderr")) continue;
    if (is_scalar(value)) {
      numbers.push_back({escape_xml(key), number_cell(o.result, key)});
    } else if (value.is_object()) {
      for (const auto& [inner, v] : value.items()) {
        if (is_scalar(v) && !inner.ends_with("_stderr")) {
          numbers.push_back({escape_xml(key + "." + inner), number_cell(value, inner)});
        }
      }
    } else if (value.is_array() && !value.empty() && value.front().is_object()) {
      tables.emplace_back(key, value);
    }
  }
  if (!numbers.empty()) page.table({"field", "value"}, numbers);
  for (const auto& [key, rows_json] : tables) {
    std::vector<std::string> header;
    for (const auto& [field, v] : rows_json.front().items()) {
      if (is_scalar(v) && !field.ends_with("_stderr")) header.push_back(field);
    }
    std::vector<std::vector<std::string>> rows;
    for (const json& row : rows_json) {
      std::vector<std::string> cells;
      for (const std::string& field : header) {
        cells.push_back(number_cell(row, field));
      }
      rows.push_back(cells);
    }
    page.table(header, rows, key);
  }
  pictures(o, page);
}

// The experiments with a section of their own; the others are drawn by `generic`.
const std::vector<SectionKind>& section_kinds() {
  static const std::vector<SectionKind> kinds = {
      {"box-and-blocks", box_and_blocks}, {"grasp-rate-vs-step", grasp_rate_vs_step}, {"transition", transition},
      {"planning", planning},             {"calibration", calibration},
  };
  return kinds;
}

void (*renderer_of(const std::string& name))(const ExperimentOutput&, Page&) {
  for (const SectionKind& k : section_kinds()) {
    if (name == k.name) return k.render;
  }
  return generic;
}

// The registry's order (the paper's), unknown experiments last.
std::size_t order_of(const std::string& name) {
  const auto& entries = experiment_registry();
  for (std::size_t k = 0; k < entries.size(); ++k) {
    if (name == entries[k].name) return k;
  }
  return entries.size();
}

std::optional<ExperimentOutput> read_folder(const std::filesystem::path& folder) {
  const auto file = folder / "result.json";
  if (!std::filesystem::is_regular_file(file)) return std::nullopt;
  ExperimentOutput o;
  o.folder = folder;
  std::ifstream in(file);
  try {
    o.result = json::parse(in);
  } catch (const json::exception& e) {
    throw std::runtime_error("report: " + file.string() + " is not valid JSON: " + e.what());
  }
  if (!o.result.is_object()) throw std::runtime_error("report: " + file.string() + " is not a JSON object");
  o.name = o.result.value("experiment", std::filesystem::absolute(folder).lexically_normal().filename().string());
  if (o.name.empty()) o.name = std::filesystem::absolute(folder).parent_path().filename().string();
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    const auto extension = entry.path().extension();
    if (entry.is_regular_file() && (extension == ".svg" || extension == ".png")) o.pictures.push_back(entry.path());
  }
  std::sort(o.pictures.begin(), o.pictures.end());
  return o;
}

std::string id_of(const ExperimentOutput& o) { return "x-" + o.folder.filename().string(); }

void reproducibility(const std::vector<ExperimentOutput>& outputs, const ReportContext& context, Page& page) {
  page.heading(2, "Reproducibility", "reproducibility");
  std::vector<std::vector<std::string>> rows;
  for (const ExperimentOutput& o : outputs) {
    const json p = o.result.value("provenance", json::object());
    const json machine = p.value("machine", json::object());
    std::string wall = "–";
    if (const auto s = number_at(o.result, "wall_time_s").value_or(number_at(p, "wall_time_s").value_or(-1.0)); s >= 0) {
      wall = fixed(s / 60.0, 1) + " min";
    }
    rows.push_back({escape_xml(o.name), "<code>" + escape_xml(o.result.value("command", std::string("–"))) + "</code>",
                    escape_xml(cell_text(o.result.value("seed", json()))), wall, escape_xml(p.value("commit", std::string("–"))),
                    escape_xml(cell_text(machine.value("cpu", json())) + ", " + cell_text(machine.value("cores", json())) +
                           " cores, " + cell_text(machine.value("os", json()))),
                    escape_xml(p.value("time_utc", std::string("–")))});
  }
  page.table({"experiment", "command", "seed", "wall time", "commit", "machine", "finished (UTC)"}, rows);
  const json& p = context.provenance;
  if (p.is_object()) {
    page.paragraph("This page was written at " + p.value("time_utc", std::string("?")) + " by pickahead " +
                   p.value("commit", std::string("?")) + " (pickahead report).");
  }
}

constexpr const char* style = R"(body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:1em 0;font-size:14px}td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}
td{white-space:nowrap}td:first-child,th:first-child{text-align:left;white-space:normal}caption{text-align:left;font-weight:bold;padding:4px 0}
figure{display:inline-block;margin:0.5em 1em 0.5em 0;vertical-align:top}figure img{max-width:100%;border:1px solid #eee}
figcaption{font-size:13px;color:#555}code{font-size:12px;word-break:break-all}.row{display:flex;flex-wrap:wrap}
nav a{margin-right:1em}.what{color:#444})";

// Marks <body> with how many pictures loaded, for the browser test.
constexpr const char* image_check = R"(<script>
window.addEventListener('load', function () {
  var images = Array.prototype.slice.call(document.images);
  var loaded = images.filter(function (i) { return i.complete && i.naturalWidth > 0; }).length;
  document.body.setAttribute('data-images', loaded + '/' + images.length);
});
</script>
)";

}  // namespace

std::string box_and_blocks_pph_svg(const nlohmann::json& result) {
  std::vector<Bar> bars;
  for (const json& row : result.value("rows", json::array())) {
    const json s = row.value("summary", json::object());
    const auto pph = number_at(s, "pph");
    if (!pph) continue;
    const bool ablation = row.value("group", std::string("table")) == "ablation";
    bars.push_back({row.value("label", row.value("name", std::string("?"))), *pph, number_at(s, "pph_stderr").value_or(0.0),
                    number_at(row.value("paper", json::object()), "pph"), ablation ? "#9ab7d8" : "#1f4e9a"});
  }
  BarChartOptions options;
  options.title = "Picks per hour (± standard error)";
  options.x_label = "picks per hour";
  options.reference_label = "the paper (real robot)";
  return bar_chart_svg(bars, options);
}

std::vector<ExperimentOutput> read_experiment_outputs(const std::filesystem::path& dir) {
  if (!std::filesystem::is_directory(dir)) throw std::runtime_error("report: " + dir.string() + " is not a folder");
  std::vector<ExperimentOutput> outputs;
  if (auto own = read_folder(dir)) outputs.push_back(std::move(*own));
  std::vector<std::filesystem::path> folders;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.is_directory()) folders.push_back(entry.path());
  }
  std::sort(folders.begin(), folders.end());
  for (const auto& folder : folders) {
    if (auto o = read_folder(folder)) outputs.push_back(std::move(*o));
  }
  std::stable_sort(outputs.begin(), outputs.end(), [](const ExperimentOutput& a, const ExperimentOutput& b) {
    return order_of(a.name) < order_of(b.name);
  });
  return outputs;
}

std::string render_report_html(const std::vector<ExperimentOutput>& outputs, const ReportContext& context) {
  Page page;
  page.raw("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" + escape_xml(context.title) +
           "</title>\n<style>" + style + "</style></head>\n<body>\n");
  page.heading(1, context.title);
  page.paragraph(
      "pickahead is a C++ system for uncertainty-aware robotic bin picking after Berscheid, Meißner and Kröger, "
      "\"Learning a Generative Transition Model for Uncertainty-Aware Robotic Manipulation\" (IROS 2021). A robot with a "
      "wrist camera learns by itself to grasp and shift objects out of a bin (the manipulation model M); a generative "
      "transition model T predicts the depth image after an action with a pixel-wise uncertainty, which is propagated to "
      "each action's reward. With it the robot grasps several times without a new image and plans ahead. Every figure "
      "on this page comes from the MuJoCo simulation of the bins, the gripper and the depth camera, with the paper's "
      "robot-time model for picks per hour.");
  if (outputs.empty()) page.paragraph("No experiment results were found.");
  page.raw("<nav>");
  for (const ExperimentOutput& o : outputs) page.raw("<a href=\"#" + escape_xml(id_of(o)) + "\">" + escape_xml(o.name) + "</a>");
  page.raw("<a href=\"#reproducibility\">reproducibility</a></nav>\n");
  for (const ExperimentOutput& o : outputs) {
    const ExperimentEntry* entry = find_experiment(o.name);
    page.heading(2, entry ? entry->title : o.name, id_of(o));
    if (entry) page.raw("<p class=\"what\">" + escape_xml(entry->what) + "</p>\n");
    renderer_of(o.name)(o, page);
  }
  reproducibility(outputs, context, page);
  page.raw(image_check);
  page.raw("</body></html>\n");
  return page.str();
}

std::filesystem::path write_report(const std::vector<ExperimentOutput>& outputs, const ReportContext& context,
                                   const std::filesystem::path& out) {
  const auto file = out / "index.html";
  write_file_atomically(file, render_report_html(outputs, context));
  return file;
}

}  // namespace pickahead
