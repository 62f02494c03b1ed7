#pragma once
// Small SVG line plots for figures people look at (learning curves); no plotting library needed.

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

}  // namespace pickahead
