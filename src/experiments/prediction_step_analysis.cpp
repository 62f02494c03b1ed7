#include "pickahead/experiments/prediction_step_analysis.hpp"

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

#include "pickahead/plot/plot.hpp"
#include "pickahead/stats/polynomial.hpp"
#include "pickahead/stats/summary.hpp"

namespace pickahead {

namespace {

constexpr int pph_grid_points = 10000;    // of optimal_prediction_step's first search
constexpr int golden_iterations = 100;    // then ~1e-21 of a grid interval: to double precision
constexpr double seconds_per_hour = 3600.0;
constexpr int fit_curve_points = 200;   // of the fitted curves in the plot

using stats::mean;

double pearson(const std::vector<double>& a, const std::vector<double>& b) {
  const double ma = mean(a), mb = mean(b);
  double sab = 0.0, saa = 0.0, sbb = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return saa > 0.0 && sbb > 0.0 ? sab / std::sqrt(saa * sbb) : 0.0;
}

// Ranks from 1, ties sharing their mean rank.
std::vector<double> ranks(const std::vector<double>& v) {
  std::vector<std::size_t> order(v.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return v[a] < v[b]; });
  std::vector<double> r(v.size());
  for (std::size_t i = 0; i < order.size();) {
    std::size_t j = i;
    while (j + 1 < order.size() && v[order[j + 1]] == v[order[i]]) ++j;
    const double rank = 0.5 * static_cast<double>(i + j) + 1.0;
    for (std::size_t k = i; k <= j; ++k) r[order[k]] = rank;
    i = j + 1;
  }
  return r;
}

// psi - alpha sigma_a of a record.
double lower_bound(const StepRecord& r, double alpha) { return r.estimated_reward - alpha * r.sigma_a; }

Reliability reliability_of(const std::vector<const StepRecord*>& records, double alpha, int bins) {
  std::vector<double> estimates, outcomes;
  for (const StepRecord* r : records) {
    estimates.push_back(lower_bound(*r, alpha));
    outcomes.push_back(r->success ? 1.0 : 0.0);
  }
  return reliability_table(estimates, outcomes, bins);
}

SigmaFormCorrelation correlate(const std::vector<double>& form2, const std::vector<double>& mc2) {
  SigmaFormCorrelation c;
  c.count = static_cast<int>(form2.size());
  if (form2.empty()) return c;
  std::vector<double> form_sigma(form2.size()), mc_sigma(mc2.size());
  std::transform(form2.begin(), form2.end(), form_sigma.begin(), [](double v) { return std::sqrt(std::max(0.0, v)); });
  std::transform(mc2.begin(), mc2.end(), mc_sigma.begin(), [](double v) { return std::sqrt(std::max(0.0, v)); });
  c.pearson = pearson(form_sigma, mc_sigma);
  c.spearman = pearson(ranks(form2), ranks(mc2));
  const double m = mean(mc2);
  c.ratio = m > 0.0 ? mean(form2) / m : 0.0;
  return c;
}

nlohmann::json to_json(const SigmaFormCorrelation& c) {
  return {{"count", c.count}, {"pearson_sigma", c.pearson}, {"spearman", c.spearman}, {"ratio_to_mc", c.ratio}};
}

}  // namespace

double picks_per_hour(const std::vector<double>& rate, double t, double grasp_s, double image_s) {
  return seconds_per_hour * stats::evaluate_polynomial(rate, t) / (grasp_s + image_s / t);
}

double optimal_prediction_step(const std::vector<double>& rate, double grasp_s, double image_s, double t_max) {
  if (!(t_max > 0.0) || !(grasp_s > 0.0) || !(image_s > 0.0)) {
    throw std::invalid_argument("optimal_prediction_step: t_max " + std::to_string(t_max) + ", t_G " +
                                std::to_string(grasp_s) + " s and t_I " + std::to_string(image_s) +
                                " s must be > 0");
  }
  const auto pph = [&](double t) { return picks_per_hour(rate, t, grasp_s, image_s); };
  const double h = t_max / pph_grid_points;
  int best = 1;
  for (int k = 2; k <= pph_grid_points; ++k) {
    if (pph(k * h) > pph(best * h)) best = k;
  }
  // Golden section on the grid neighbours of the best point (PPH is smooth there).
  double lo = std::max(h * 1e-3, (best - 1) * h), hi = std::min(t_max, (best + 1) * h);
  const double ratio = (std::sqrt(5.0) - 1.0) / 2.0;
  double a = hi - ratio * (hi - lo), b = lo + ratio * (hi - lo);
  for (int i = 0; i < golden_iterations; ++i) {
    if (pph(a) < pph(b)) {
      lo = a;
      a = b;
      b = lo + ratio * (hi - lo);
    } else {
      hi = b;
      b = a;
      a = hi - ratio * (hi - lo);
    }
  }
  const double t = 0.5 * (lo + hi);
  return pph(t) >= pph(t_max) ? t : t_max;
}

nlohmann::json Reliability::to_json() const {
  nlohmann::json table = nlohmann::json::array();
  for (const auto& b : bins) {
    table.push_back({{"lower", b.lower}, {"upper", b.upper}, {"count", b.count}, {"mean_estimate", b.mean_estimate},
                     {"success_rate", b.success_rate}});
  }
  return {{"count", count}, {"ece", expected_calibration_error}, {"bins", table}};
}

Reliability reliability_table(const std::vector<double>& estimates, const std::vector<double>& outcomes, int bins) {
  if (estimates.size() != outcomes.size()) {
    throw std::invalid_argument("reliability_table: " + std::to_string(estimates.size()) + " estimates, " +
                                std::to_string(outcomes.size()) + " outcomes");
  }
  if (bins < 1) throw std::invalid_argument("reliability_table: bins = " + std::to_string(bins) + " < 1");
  Reliability table;
  table.count = static_cast<int>(estimates.size());
  std::vector<double> estimate_sum(static_cast<std::size_t>(bins), 0.0), outcome_sum(static_cast<std::size_t>(bins), 0.0);
  table.bins.resize(static_cast<std::size_t>(bins));
  for (std::size_t i = 0; i < estimates.size(); ++i) {
    const double e = std::clamp(estimates[i], 0.0, 1.0);
    const auto b = static_cast<std::size_t>(std::min(bins - 1, static_cast<int>(e * bins)));
    ++table.bins[b].count;
    estimate_sum[b] += e;
    outcome_sum[b] += outcomes[i];
  }
  for (std::size_t b = 0; b < table.bins.size(); ++b) {
    ReliabilityBin& bin = table.bins[b];
    bin.lower = static_cast<double>(b) / bins;
    bin.upper = static_cast<double>(b + 1) / bins;
    if (bin.count == 0) continue;
    bin.mean_estimate = estimate_sum[b] / bin.count;
    bin.success_rate = outcome_sum[b] / bin.count;
    table.expected_calibration_error +=
        static_cast<double>(bin.count) / table.count * std::abs(bin.success_rate - bin.mean_estimate);
  }
  return table;
}

nlohmann::json step_records_to_json(const std::vector<StepRecord>& records) {
  nlohmann::json out = nlohmann::json::array();
  const auto optional = [](const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); };
  for (const StepRecord& r : records) {
    out.push_back({{"seed", r.episode_seed}, {"step", r.step}, {"estimated_reward", r.estimated_reward},
                   {"sigma_a", r.sigma_a}, {"success", r.success}, {"objects_left", r.objects_left},
                   {"sigma2_literal", optional(r.sigma2_literal)}, {"sigma2_shortcut", optional(r.sigma2_shortcut)},
                   {"sigma2_mc", optional(r.sigma2_mc)}, {"psi_truth", optional(r.psi_truth)}});
  }
  return out;
}

std::vector<StepRecord> step_records_from_json(const nlohmann::json& json) {
  std::vector<StepRecord> records;
  const auto optional = [](const nlohmann::json& v) { return v.is_null() ? std::nullopt : std::optional<double>(v.get<double>()); };
  for (const nlohmann::json& j : json) {
    StepRecord r;
    r.episode_seed = j.at("seed").get<std::uint64_t>();
    r.step = j.at("step").get<int>();
    r.estimated_reward = j.at("estimated_reward").get<double>();
    r.sigma_a = j.at("sigma_a").get<double>();
    r.success = j.at("success").get<bool>();
    r.objects_left = j.at("objects_left").get<int>();
    r.sigma2_literal = optional(j.at("sigma2_literal"));
    r.sigma2_shortcut = optional(j.at("sigma2_shortcut"));
    r.sigma2_mc = optional(j.at("sigma2_mc"));
    if (j.contains("psi_truth")) r.psi_truth = optional(j["psi_truth"]);  // absent in records of older runs
    records.push_back(r);
  }
  return records;
}

namespace {

SigmaCalibrationGroup sigma_group(const std::vector<const StepRecord*>& records) {
  SigmaCalibrationGroup g;
  g.count = static_cast<int>(records.size());
  if (records.empty()) return g;
  double sigma2 = 0.0, error2 = 0.0, abs_error = 0.0;
  int within1 = 0, within2 = 0;
  g.sigma_lower = records.front()->sigma_a;
  g.sigma_upper = records.front()->sigma_a;
  for (const StepRecord* r : records) {
    const double e = std::abs(r->estimated_reward - *r->psi_truth);
    sigma2 += r->sigma_a * r->sigma_a;
    error2 += e * e;
    abs_error += e;
    within1 += e <= r->sigma_a;
    within2 += e <= 2 * r->sigma_a;
    g.sigma_lower = std::min(g.sigma_lower, r->sigma_a);
    g.sigma_upper = std::max(g.sigma_upper, r->sigma_a);
  }
  const double n = g.count;
  g.rms_sigma_a = std::sqrt(sigma2 / n);
  g.rms_error = std::sqrt(error2 / n);
  g.mean_abs_error = abs_error / n;
  g.within_1sigma = within1 / n;
  g.within_2sigma = within2 / n;
  return g;
}

nlohmann::json to_json(const SigmaCalibrationGroup& g) {
  return {{"step", g.step},         {"sigma_lower", g.sigma_lower},       {"sigma_upper", g.sigma_upper},
          {"count", g.count},       {"rms_sigma_a", g.rms_sigma_a},       {"rms_error", g.rms_error},
          {"mean_abs_error", g.mean_abs_error}, {"within_1sigma", g.within_1sigma}, {"within_2sigma", g.within_2sigma}};
}

}  // namespace

nlohmann::json SigmaCalibration::to_json() const {
  nlohmann::json steps = nlohmann::json::array(), table = nlohmann::json::array();
  for (const auto& g : by_step) steps.push_back(pickahead::to_json(g));
  for (const auto& g : bins) table.push_back(pickahead::to_json(g));
  return {{"count", count}, {"all", pickahead::to_json(all)}, {"by_step", steps}, {"bins", table}};
}

SigmaCalibration sigma_calibration(const std::vector<StepRecord>& records, int bins) {
  std::vector<const StepRecord*> with_truth, measured;
  for (const StepRecord& r : records) {
    if (r.psi_truth) (r.step > 0 ? with_truth : measured).push_back(&r);
  }
  SigmaCalibration out;
  out.count = static_cast<int>(with_truth.size());
  out.all = sigma_group(with_truth);
  if (!measured.empty()) out.by_step.push_back(sigma_group(measured));
  int largest = 0;
  for (const StepRecord* r : with_truth) largest = std::max(largest, r->step);
  for (int t = 1; t <= largest; ++t) {
    std::vector<const StepRecord*> at;
    for (const StepRecord* r : with_truth) {
      if (r->step == t) at.push_back(r);
    }
    if (at.empty()) continue;
    SigmaCalibrationGroup g = sigma_group(at);
    g.step = t;
    out.by_step.push_back(g);
  }
  std::stable_sort(with_truth.begin(), with_truth.end(),
                   [](const StepRecord* a, const StepRecord* b) { return a->sigma_a < b->sigma_a; });
  const std::size_t n = with_truth.size(), k = std::min<std::size_t>(static_cast<std::size_t>(std::max(bins, 1)), n);
  for (std::size_t b = 0; b < k; ++b) {
    const std::vector<const StepRecord*> part(with_truth.begin() + static_cast<std::ptrdiff_t>(b * n / k),
                                              with_truth.begin() + static_cast<std::ptrdiff_t>((b + 1) * n / k));
    out.bins.push_back(sigma_group(part));
  }
  return out;
}

PredictionStepAnalysis analyse_prediction_steps(const std::vector<StepRecord>& records, const StepAnalysisConfig& config) {
  if (records.empty()) throw std::invalid_argument("analyse_prediction_steps: no grasps recorded");
  PredictionStepAnalysis out;
  out.config = config;
  int last_step = 0;
  for (const StepRecord& r : records) {
    if (r.step < 0) throw std::invalid_argument("analyse_prediction_steps: step " + std::to_string(r.step) + " < 0");
    last_step = std::max(last_step, r.step);
  }
  std::vector<std::vector<const StepRecord*>> by_step(static_cast<std::size_t>(last_step) + 1);
  std::vector<const StepRecord*> all, predicted;
  for (const StepRecord& r : records) {
    by_step[static_cast<std::size_t>(r.step)].push_back(&r);
    all.push_back(&r);
    if (r.step > 0) predicted.push_back(&r);
  }

  std::vector<double> fit_t, fit_rate, fit_sigma2, fit_weight;
  for (std::size_t t = 0; t < by_step.size(); ++t) {
    const auto& grasps = by_step[t];
    StepStatistics s;
    s.step = static_cast<int>(t);
    s.attempts = static_cast<int>(grasps.size());
    std::vector<double> sigma2, objects, psi, bound;
    SigmaFormMeans& forms = s.sigma_forms;
    for (const StepRecord* r : grasps) {
      s.successes += r->success ? 1 : 0;
      sigma2.push_back(r->sigma_a * r->sigma_a);
      objects.push_back(r->objects_left);
      psi.push_back(r->estimated_reward);
      bound.push_back(lower_bound(*r, config.alpha));
      if (r->sigma2_literal && r->sigma2_shortcut && r->sigma2_mc) {
        ++forms.count;
        forms.exact += r->sigma_a * r->sigma_a;
        forms.literal += *r->sigma2_literal;
        forms.shortcut += *r->sigma2_shortcut;
        forms.mc += *r->sigma2_mc;
      }
    }
    if (forms.count > 0) {
      for (double* v : {&forms.exact, &forms.literal, &forms.shortcut, &forms.mc}) *v /= forms.count;
    }
    if (s.attempts > 0) {
      const double p = static_cast<double>(s.successes) / s.attempts;
      s.grasp_rate = p;
      s.grasp_rate_stderr = std::sqrt(p * (1.0 - p) / s.attempts);
      s.sigma_a2_mean = mean(sigma2);
      s.sigma_a2_stderr = stats::standard_error(sigma2);
      s.objects_left_mean = mean(objects);
      s.estimated_reward_mean = mean(psi);
      s.lower_bound_mean = mean(bound);
      s.ece_psi = reliability_of(grasps, 0.0, config.calibration_bins).expected_calibration_error;
      s.ece_lower_bound = reliability_of(grasps, config.alpha, config.calibration_bins).expected_calibration_error;
      fit_t.push_back(static_cast<double>(t));
      fit_rate.push_back(s.grasp_rate);
      fit_sigma2.push_back(s.sigma_a2_mean);
      fit_weight.push_back(s.attempts);
    }
    out.attempts += s.attempts;
    out.steps.push_back(s);
  }
  int successes = 0;
  for (const auto& s : out.steps) successes += s.successes;
  out.grasp_rate = static_cast<double>(successes) / out.attempts;

  // Quadratic fits need three steps with grasps; with fewer, the degree the steps allow.
  const int degree = std::min(2, static_cast<int>(fit_t.size()) - 1);
  out.fit = stats::fit_polynomial(fit_t, fit_rate, fit_weight, degree);
  std::vector<double> log_t, log_sigma2, log_weight;
  for (std::size_t k = 0; k < fit_t.size(); ++k) {
    if (fit_t[k] < 1.0 || fit_sigma2[k] <= 0.0) continue;
    log_t.push_back(std::log(fit_t[k]));
    log_sigma2.push_back(std::log(fit_sigma2[k]));
    log_weight.push_back(fit_weight[k]);
  }
  out.fit.resize(3, 0.0);
  const double t_max = std::max(1.0, static_cast<double>(last_step));
  out.t_star = optimal_prediction_step(out.fit, config.grasp_s, config.image_s, t_max);
  out.t_star_at_boundary = out.t_star >= t_max;
  out.pph_at_t_star = picks_per_hour(out.fit, out.t_star, config.grasp_s, config.image_s);
  if (log_t.size() >= 2) {
    const std::vector<double> line = stats::fit_polynomial(log_t, log_sigma2, log_weight, 1);
    out.sigma_a2_power_a = std::exp(line[0]);
    out.sigma_a2_power_b = line[1];
    out.sigma_image2 = out.sigma_a2_power_a * std::pow(out.t_star, out.sigma_a2_power_b);
  }

  out.psi_all = reliability_of(all, 0.0, config.calibration_bins);
  out.lower_bound_all = reliability_of(all, config.alpha, config.calibration_bins);
  out.psi_predicted = reliability_of(predicted, 0.0, config.calibration_bins);
  out.lower_bound_predicted = reliability_of(predicted, config.alpha, config.calibration_bins);
  if (!predicted.empty()) {
    std::vector<double> alphas = {0.0};
    for (int k = 0; k < config.alpha_grid_points; ++k) {
      const double f = config.alpha_grid_points > 1 ? static_cast<double>(k) / (config.alpha_grid_points - 1) : 0.0;
      alphas.push_back(config.alpha_grid_min * std::pow(config.alpha_grid_max / config.alpha_grid_min, f));
    }
    out.ece_at_alpha_best = reliability_of(predicted, 0.0, config.calibration_bins).expected_calibration_error;
    for (const double alpha : alphas) {
      const double ece = reliability_of(predicted, alpha, config.calibration_bins).expected_calibration_error;
      if (ece < out.ece_at_alpha_best) {
        out.ece_at_alpha_best = ece;
        out.alpha_best_ece = alpha;
      }
    }
  }

  std::vector<double> exact2, literal2, shortcut2, mc2;
  for (const StepRecord* r : predicted) {
    if (!(r->sigma2_literal && r->sigma2_shortcut && r->sigma2_mc)) continue;
    exact2.push_back(r->sigma_a * r->sigma_a);
    literal2.push_back(*r->sigma2_literal);
    shortcut2.push_back(*r->sigma2_shortcut);
    mc2.push_back(*r->sigma2_mc);
  }
  out.exact_vs_mc = correlate(exact2, mc2);
  out.literal_vs_mc = correlate(literal2, mc2);
  out.shortcut_vs_mc = correlate(shortcut2, mc2);
  const double exact_mean = mean(exact2);
  out.sigma_scale_mc = exact_mean > 0.0 ? std::sqrt(mean(mc2) / exact_mean) : 0.0;
  return out;
}

nlohmann::json PredictionStepAnalysis::to_json() const {
  nlohmann::json rows = nlohmann::json::array(), calibration_rows = nlohmann::json::array(),
                 form_rows = nlohmann::json::array();
  for (const StepStatistics& s : steps) {
    rows.push_back({{"step", s.step},
                    {"attempts", s.attempts},
                    {"successes", s.successes},
                    {"grasp_rate", s.grasp_rate},
                    {"grasp_rate_stderr", s.grasp_rate_stderr},
                    {"sigma_a2_mean", s.sigma_a2_mean},
                    {"sigma_a2_stderr", s.sigma_a2_stderr},
                    {"objects_left_mean", s.objects_left_mean}});
    calibration_rows.push_back({{"step", s.step},
                                {"attempts", s.attempts},
                                {"grasp_rate", s.grasp_rate},
                                {"estimated_reward_mean", s.estimated_reward_mean},
                                {"lower_bound_mean", s.lower_bound_mean},
                                {"ece_psi", s.ece_psi},
                                {"ece_lower_bound", s.ece_lower_bound}});
    const SigmaFormMeans& f = s.sigma_forms;
    const auto ratio = [&](double v) { return f.mc > 0.0 ? nlohmann::json(v / f.mc) : nlohmann::json(nullptr); };
    if (f.count > 0) {
      form_rows.push_back({{"step", s.step},
                           {"count", f.count},
                           {"exact", f.exact},
                           {"literal", f.literal},
                           {"shortcut", f.shortcut},
                           {"mc", f.mc},
                           {"exact_to_mc", ratio(f.exact)},
                           {"literal_to_mc", ratio(f.literal)},
                           {"shortcut_to_mc", ratio(f.shortcut)}});
    }
  }
  return {{"steps", rows},
          {"fit", fit},
          {"t_star", t_star},
          {"t_star_at_boundary", t_star_at_boundary},
          {"pph_at_t_star", pph_at_t_star},
          {"sigma_image2", sigma_image2},
          {"sigma_a2_fit", {{"form", "a t^b"}, {"a", sigma_a2_power_a}, {"b", sigma_a2_power_b}}},
          {"attempts", attempts},
          {"grasp_rate", grasp_rate},
          {"grasp_s", config.grasp_s},
          {"image_s", config.image_s},
          {"alpha", config.alpha},
          {"calibration",
           {{"by_step", calibration_rows},
            {"psi", psi_all.to_json()},
            {"lower_bound", lower_bound_all.to_json()},
            {"psi_predicted", psi_predicted.to_json()},
            {"lower_bound_predicted", lower_bound_predicted.to_json()},
            {"alpha_best_ece", alpha_best_ece},
            {"ece_at_alpha_best", ece_at_alpha_best}}},
          {"sigma_forms",
           {{"by_step", form_rows},
            {"exact", pickahead::to_json(exact_vs_mc)},
            {"literal", pickahead::to_json(literal_vs_mc)},
            {"shortcut", pickahead::to_json(shortcut_vs_mc)},
            {"sigma_scale_mc", sigma_scale_mc}}}};
}

std::string prediction_step_svg(const PredictionStepAnalysis& a, const std::string& title) {
  ErrorBarSeries rate{"grasp rate (+- s.e.)", {}, {}, {}, "#1f4e9a"};
  ErrorBarSeries sigma{"sigma_a^2 (+- s.e.)", {}, {}, {}, "#c0392b", true};
  double sigma_max = 0.0;
  for (const StepStatistics& s : a.steps) {
    if (s.attempts == 0) continue;
    rate.x.push_back(s.step);
    rate.y.push_back(s.grasp_rate);
    rate.error.push_back(s.grasp_rate_stderr);
    sigma.x.push_back(s.step);
    sigma.y.push_back(s.sigma_a2_mean);
    sigma.error.push_back(s.sigma_a2_stderr);
    sigma_max = std::max(sigma_max, s.sigma_a2_mean + s.sigma_a2_stderr);
  }
  const double t_max = a.steps.empty() ? 1.0 : std::max(1.0, static_cast<double>(a.steps.back().step));
  char label[160];
  std::snprintf(label, sizeof label, "fit %.4f %+.4f t %+.5f t^2", a.fit[0], a.fit[1], a.fit[2]);
  ErrorBarSeries rate_fit{label, {}, {}, {}, "#1f4e9a", false, false, true, true};
  ErrorBarSeries sigma_fit{"sigma_a^2 fit a t^b", {}, {}, {}, "#c0392b", true, false, true, true};
  for (int k = 0; k <= fit_curve_points; ++k) {
    const double t = t_max * k / fit_curve_points;
    rate_fit.x.push_back(t);
    rate_fit.y.push_back(stats::evaluate_polynomial(a.fit, t));
    sigma_fit.x.push_back(t);
    sigma_fit.y.push_back(a.sigma_a2_power_a * std::pow(t, a.sigma_a2_power_b));
  }
  DualAxisPlotOptions o;
  o.title = title;
  o.x_label = "prediction step t (actions since the last image)";
  o.y_label = "grasp rate";
  o.y2_label = "uncertainty sigma_a^2 (reward^2)";
  o.x_min = 0.0;
  o.x_max = t_max;
  o.y_min = 0.0;
  o.y_max = 1.05;
  o.y2_max = sigma_max > 0.0 ? 1.1 * sigma_max : 1.0;
  char marker[160];
  std::snprintf(marker, sizeof marker, "t* = %.2f, sigma_image^2 = %.3g", a.t_star, a.sigma_image2);
  o.vertical_markers.push_back({a.t_star, marker});
  // Lower left: grasp rates keep to the top, sigma_a^2 rises towards the right.
  o.legend_x_fraction = 0.03;
  o.legend_y_fraction = 0.55;
  return dual_axis_plot_svg({rate, rate_fit, sigma, sigma_fit}, o);
}

}  // namespace pickahead
