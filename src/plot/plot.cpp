#include "pickahead/plot/plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <sstream>

#include "pickahead/core/text.hpp"

namespace pickahead {

namespace {

// The SVG element on a white background.
void svg_begin(std::ostringstream& svg, int width_px, int height_px) {
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width_px << "\" height=\"" << height_px
      << "\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
}

// svg_begin with the title at the top (line and two-axis plots).
void svg_begin_with_title(std::ostringstream& svg, int width_px, int height_px, const std::string& title) {
  svg_begin(svg, width_px, height_px);
  svg << "<text x=\"" << width_px / 2 << "\" y=\"22\" text-anchor=\"middle\" font-size=\"15\">" << escape_xml(title)
      << "</text>\n";
}

// A "nice" tick step for a range: 1, 2 or 5 times a power of ten, about `ticks` per range.
double tick_step(double range, int ticks) {
  const double raw = range / std::max(1, ticks);
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  for (const double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * power >= raw) return m * power;
  }
  return 10 * power;
}

// The plot area in the SVG: its corner, size, and the SVG's height.
struct PlotArea {
  double left, top, width, height;
  int svg_height_px;
};

// Vertical grid lines with their labels every `step` from x_min to x_max, the frame of the plot area,
// the x axis label below it and the (left) y axis label beside it.
void x_grid_and_frame(std::ostringstream& svg, const PlotArea& a, double x_min, double x_max, double step,
                      const std::function<double(double)>& px, const std::string& x_label,
                      const std::string& y_label) {
  char buffer[256];
  for (double x = std::ceil(x_min / step - 1e-9) * step; x <= x_max + 1e-9 * step; x += step) {
    std::snprintf(buffer, sizeof buffer,
                  "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#ddd\"/><text x=\"%.1f\" y=\"%.1f\" "
                  "text-anchor=\"middle\">%g</text>\n",
                  px(x), a.top, px(x), a.top + a.height, px(x), a.top + a.height + 16, x + 0.0);  // no "-0"
    svg << buffer;
  }
  svg << "<rect x=\"" << a.left << "\" y=\"" << a.top << "\" width=\"" << a.width << "\" height=\"" << a.height
      << "\" fill=\"none\" stroke=\"black\"/>\n";
  svg << "<text x=\"" << a.left + a.width / 2 << "\" y=\"" << a.svg_height_px - 12 << "\" text-anchor=\"middle\">"
      << escape_xml(x_label) << "</text>\n";
  svg << "<text transform=\"translate(18," << a.top + a.height / 2 << ") rotate(-90)\" text-anchor=\"middle\">"
      << escape_xml(y_label) << "</text>\n";
}

}  // namespace

std::string line_plot_svg(const std::vector<PlotSeries>& series, const PlotOptions& o) {
  double x_min = 1e300, x_max = -1e300;
  for (const auto& s : series) {
    for (const double x : s.x) {
      x_min = std::min(x_min, x);
      x_max = std::max(x_max, x);
    }
  }
  if (x_min > x_max) x_min = 0, x_max = 1;
  if (x_max == x_min) x_max = x_min + 1;
  x_min = std::min(0.0, x_min);
  const double left = 70, right = 20, top = 40, bottom = 55;
  const double w = o.width_px - left - right, h = o.height_px - top - bottom;
  auto px = [&](double x) { return left + (x - x_min) / (x_max - x_min) * w; };
  auto py = [&](double y) { return top + (1.0 - (y - o.y_min) / (o.y_max - o.y_min)) * h; };
  std::ostringstream svg;
  char buffer[256];
  svg_begin_with_title(svg, o.width_px, o.height_px, o.title);
  // Grid and ticks.
  const double ys = tick_step(o.y_max - o.y_min, 5);
  for (double y = o.y_min; y <= o.y_max + 1e-9; y += ys) {
    std::snprintf(buffer, sizeof buffer,
                  "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#ddd\"/><text x=\"%.1f\" y=\"%.1f\" "
                  "text-anchor=\"end\">%g</text>\n",
                  left, py(y), left + w, py(y), left - 6, py(y) + 4, y);
    svg << buffer;
  }
  x_grid_and_frame(svg, {left, top, w, h, o.height_px}, x_min, x_max, tick_step(x_max - x_min, 6), px, o.x_label,
                   o.y_label);
  for (std::size_t k = 0; k < series.size(); ++k) {
    const auto& s = series[k];
    svg << "<polyline fill=\"none\" stroke=\"" << s.color << "\" stroke-width=\"2\" points=\"";
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      std::snprintf(buffer, sizeof buffer, "%.1f,%.1f ", px(s.x[i]), py(s.y[i]));
      svg << buffer;
    }
    svg << "\"/>\n";
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      std::snprintf(buffer, sizeof buffer, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"3\" fill=\"%s\"/>\n", px(s.x[i]),
                    py(s.y[i]), s.color.c_str());
      svg << buffer;
    }
    const double ly = top + 16 + 18 * static_cast<double>(k);
    std::snprintf(buffer, sizeof buffer,
                  "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"%s\" stroke-width=\"2\"/><text "
                  "x=\"%.1f\" y=\"%.1f\">",
                  left + 12, ly, left + 36, ly, s.color.c_str(), left + 42, ly + 4);
    svg << buffer << escape_xml(s.label) << "</text>\n";
  }
  svg << "</svg>\n";
  return svg.str();
}

std::string dual_axis_plot_svg(const std::vector<ErrorBarSeries>& series, const DualAxisPlotOptions& o) {
  const double left = 70, right = 80, top = 40, bottom = 55;
  const double w = o.width_px - left - right, h = o.height_px - top - bottom;
  const double x_span = o.x_max > o.x_min ? o.x_max - o.x_min : 1.0;
  const auto px = [&](double x) { return left + (std::clamp(x, o.x_min, o.x_min + x_span) - o.x_min) / x_span * w; };
  const auto py = [&](double y, bool right_axis) {
    const double lo = right_axis ? o.y2_min : o.y_min, hi = right_axis ? o.y2_max : o.y_max;
    const double span = hi > lo ? hi - lo : 1.0;
    return top + (1.0 - (std::clamp(y, lo, lo + span) - lo) / span) * h;
  };
  std::ostringstream svg;
  char buffer[320];
  svg_begin_with_title(svg, o.width_px, o.height_px, o.title);
  // Ticks: the left axis with a grid, the right axis with labels only, the x axis with a grid.
  for (const bool right_axis : {false, true}) {
    const double lo = right_axis ? o.y2_min : o.y_min, hi = right_axis ? o.y2_max : o.y_max;
    const double step = tick_step(hi - lo, 5);
    for (double y = std::ceil(lo / step - 1e-9) * step; y <= hi + 1e-9 * step; y += step) {
      const double yy = py(y, right_axis);
      if (!right_axis) {
        std::snprintf(buffer, sizeof buffer,
                      "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#ddd\"/>\n", left, yy, left + w, yy);
        svg << buffer;
      }
      std::snprintf(buffer, sizeof buffer, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"%s\">%g</text>\n",
                    right_axis ? left + w + 6 : left - 6, yy + 4, right_axis ? "start" : "end", y + 0.0);  // no "-0"
      svg << buffer;
    }
  }
  x_grid_and_frame(svg, {left, top, w, h, o.height_px}, o.x_min, o.x_max, tick_step(x_span, 10), px, o.x_label,
                   o.y_label);
  svg << "<text transform=\"translate(" << o.width_px - 14 << "," << top + h / 2
      << ") rotate(90)\" text-anchor=\"middle\">" << escape_xml(o.y2_label) << "</text>\n";
  for (const auto& m : o.vertical_markers) {
    std::snprintf(buffer, sizeof buffer,
                  "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#666\" stroke-dasharray=\"6,4\"/>"
                  "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\" fill=\"#444\">",
                  px(m.x), top, px(m.x), top + h, px(m.x), top - 4);
    svg << buffer << escape_xml(m.label) << "</text>\n";
  }
  for (std::size_t k = 0; k < series.size(); ++k) {
    const auto& s = series[k];
    const std::size_t n = std::min(s.x.size(), s.y.size());
    const char* dash = s.dashed ? " stroke-dasharray=\"5,3\"" : "";
    if (s.line) {
      svg << "<polyline fill=\"none\" stroke=\"" << s.color << "\" stroke-width=\"2\"" << dash << " points=\"";
      for (std::size_t i = 0; i < n; ++i) {
        std::snprintf(buffer, sizeof buffer, "%.1f,%.1f ", px(s.x[i]), py(s.y[i], s.right_axis));
        svg << buffer;
      }
      svg << "\"/>\n";
    }
    for (std::size_t i = 0; i < n && s.markers; ++i) {
      const double x = px(s.x[i]), y = py(s.y[i], s.right_axis);
      if (i < s.error.size()) {
        const double y0 = py(s.y[i] - s.error[i], s.right_axis), y1 = py(s.y[i] + s.error[i], s.right_axis);
        std::snprintf(buffer, sizeof buffer,
                      "<path d=\"M%.1f %.1fV%.1fM%.1f %.1fH%.1fM%.1f %.1fH%.1f\" stroke=\"%s\" fill=\"none\"/>\n", x, y0,
                      y1, x - 4, y0, x + 4, x - 4, y1, x + 4, s.color.c_str());
        svg << buffer;
      }
      std::snprintf(buffer, sizeof buffer, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"3.5\" fill=\"%s\"/>\n", x, y,
                    s.color.c_str());
      svg << buffer;
    }
    const double lx = left + o.legend_x_fraction * w, ly = top + o.legend_y_fraction * h + 16 + 18 * static_cast<double>(k);
    std::snprintf(buffer, sizeof buffer,
                  "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"%s\" stroke-width=\"2\"%s/><text "
                  "x=\"%.1f\" y=\"%.1f\">",
                  lx, ly, lx + 24, ly, s.color.c_str(), dash, lx + 30, ly + 4);
    svg << buffer << escape_xml(s.label) << "</text>\n";
  }
  svg << "</svg>\n";
  return svg.str();
}

namespace {

// At most `limit` characters (UTF-8 code points), the last one an ellipsis when cut.
std::string shortened(const std::string& text, std::size_t limit) {
  std::size_t characters = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if ((static_cast<unsigned char>(text[i]) & 0xC0) == 0x80) continue;  // a continuation byte
    if (++characters == limit) {
      std::size_t end = i + 1;
      while (end < text.size() && (static_cast<unsigned char>(text[end]) & 0xC0) == 0x80) ++end;
      return end < text.size() ? text.substr(0, i) + "\u2026" : text;
    }
  }
  return text;
}

}  // namespace

std::string bar_chart_svg(const std::vector<Bar>& bars, const BarChartOptions& o) {
  double high = 0.0;
  for (const Bar& b : bars) {
    high = std::max({high, b.value + b.error, b.reference.value_or(0.0)});
  }
  const double step0 = tick_step(std::max(1e-9, high - o.x_min), 6);
  const double x_max = o.x_max.value_or(std::max(o.x_min + step0, std::ceil(high / step0 - 1e-9) * step0));
  const double step = tick_step(x_max - o.x_min, 6);
  const double top = o.title.empty() ? 12 : 36, row = o.bar_height_px + 8;
  const double legend = o.reference_label.empty() ? 0 : 22;
  PlotArea a{230, top, o.width_px - 230.0 - 60.0, row * static_cast<double>(bars.size()) + 8, 0};
  a.svg_height_px = static_cast<int>(a.top + a.height + 44 + legend);
  const auto px = [&](double x) { return a.left + (std::clamp(x, o.x_min, x_max) - o.x_min) / (x_max - o.x_min) * a.width; };
  std::ostringstream svg;
  svg_begin(svg, o.width_px, a.svg_height_px);
  if (!o.title.empty()) {
    svg << "<text x=\"" << o.width_px / 2 << "\" y=\"20\" text-anchor=\"middle\" font-size=\"14\">" << escape_xml(o.title)
        << "</text>\n";
  }
  x_grid_and_frame(svg, a, o.x_min, x_max, step, px, o.x_label, "");
  char buffer[512];
  for (std::size_t k = 0; k < bars.size(); ++k) {
    const Bar& b = bars[k];
    const double y = a.top + 8 + row * static_cast<double>(k), mid = y + o.bar_height_px / 2.0;
    std::snprintf(buffer, sizeof buffer,
                  "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\" dominant-baseline=\"middle\">%s</text>\n"
                  "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%d\" fill=\"%s\"/>\n",
                  a.left - 6, mid, escape_xml(shortened(b.label, 34)).c_str(), px(o.x_min), y, px(b.value) - px(o.x_min), o.bar_height_px,
                  b.color.c_str());
    svg << buffer;
    if (b.error > 0) {
      std::snprintf(buffer, sizeof buffer,
                    "<path d=\"M%.1f %.1fH%.1fM%.1f %.1fV%.1fM%.1f %.1fV%.1f\" stroke=\"#333\" stroke-width=\"1.5\"/>\n",
                    px(b.value - b.error), mid, px(b.value + b.error), px(b.value - b.error), mid - 5, mid + 5,
                    px(b.value + b.error), mid - 5, mid + 5);
      svg << buffer;
    }
    if (b.reference) {
      std::snprintf(buffer, sizeof buffer,
                    "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"black\" stroke-width=\"3\"/>\n",
                    px(*b.reference), y - 2, px(*b.reference), y + o.bar_height_px + 2);
      svg << buffer;
    }
    std::snprintf(buffer, sizeof buffer, "<text x=\"%.1f\" y=\"%.1f\" dominant-baseline=\"middle\">%g</text>\n",
                  px(b.value + b.error) + 4, mid, b.value);
    svg << buffer;
  }
  if (!o.reference_label.empty()) {
    const double y = a.top + a.height + 34;
    std::snprintf(buffer, sizeof buffer,
                  "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"black\" stroke-width=\"3\"/>"
                  "<text x=\"%.1f\" y=\"%.1f\" dominant-baseline=\"middle\">%s</text>\n",
                  a.left, y - 7, a.left, y + 7, a.left + 8, y, escape_xml(o.reference_label).c_str());
    svg << buffer;
  }
  svg << "</svg>\n";
  return svg.str();
}

}  // namespace pickahead
