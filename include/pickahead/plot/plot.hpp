#pragma once
// Small SVG plots for figures people look at (learning curves, Fig. 7, bars); no plotting library needed.

#include <optional>
#include <string>
#include <vector>

namespace pickahead {

struct PlotSeries {
  std::string label;
  std::vector<double> x, y;
  std::string color = "#1f77b4";
};

struct PlotOptions {
  std::string title, x_label, y_label;
  double y_min = 0.0, y_max = 1.0;  // fixed y range (grasp rates: 0..1)
  int width_px = 640, height_px = 400;
};

std::string line_plot_svg(const std::vector<PlotSeries>& series, const PlotOptions& options);

// A series of a plot with two y axes: points with vertical error bars, or a curve (e.g. a fit).
struct ErrorBarSeries {
  std::string label;
  std::vector<double> x, y;
  std::vector<double> error;  // half-length of each point's bar; empty: no bars
  std::string color = "#1f77b4";
  bool right_axis = false;    // against the right y axis
  bool markers = true;        // draw the points
  bool line = false;          // join them
  bool dashed = false;        // the line dashed
};

struct DualAxisPlotOptions {
  std::string title, x_label, y_label, y2_label;  // y2: the right axis
  double x_min = 0.0, x_max = 1.0;
  double y_min = 0.0, y_max = 1.0;
  double y2_min = 0.0, y2_max = 1.0;
  struct Marker {
    double x = 0.0;
    std::string label;
  };
  std::vector<Marker> vertical_markers;  // dashed vertical lines, labelled at the top
  double legend_x_fraction = 0.62, legend_y_fraction = 0.0;  // legend's top-left corner in the plot area
  int width_px = 720, height_px = 420;
};

// Values outside an axis range are clipped to it.
std::string dual_axis_plot_svg(const std::vector<ErrorBarSeries>& series, const DualAxisPlotOptions& options);

// One horizontal bar: a value with an optional error bar and an optional reference mark (e.g. the paper's).
struct Bar {
  std::string label;
  double value = 0.0;
  double error = 0.0;              // half-length of the error bar; 0: none
  std::optional<double> reference;  // drawn as a black tick across the bar
  std::string color = "#1f77b4";
};

struct BarChartOptions {
  std::string title, x_label;
  std::string reference_label;  // the legend's name for the reference ticks; empty: no legend entry
  double x_min = 0.0;
  std::optional<double> x_max;  // default: the largest value + error or reference, rounded up
  int width_px = 720;
  int bar_height_px = 22;
};

// Bars top to bottom in the given order, with their labels left of the axis and values at their ends.
std::string bar_chart_svg(const std::vector<Bar>& bars, const BarChartOptions& options);

}  // namespace pickahead
