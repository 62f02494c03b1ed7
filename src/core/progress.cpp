#include "pickahead/core/progress.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <utility>

namespace pickahead {

double steady_clock_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

ProgressSink stderr_sink() {
  return [](std::string_view text) {
    std::fwrite(text.data(), 1, text.size(), stderr);
    std::fflush(stderr);
  };
}

bool stderr_is_terminal() { return isatty(fileno(stderr)) != 0; }

std::string format_duration(double seconds) {
  char text[32];
  const long s = static_cast<long>(seconds);
  if (s >= 3600) std::snprintf(text, sizeof text, "%ldh%02ldm", s / 3600, (s % 3600) / 60);
  else std::snprintf(text, sizeof text, "%ldm%02lds", s / 60, s % 60);
  return text;
}

std::string progress_bar(long long done, long long total, int width) {
  const int filled = total > 0 ? static_cast<int>(std::clamp(width * done / total, 0LL, static_cast<long long>(width))) : width;
  std::string bar = "[";
  bar.append(static_cast<std::size_t>(filled), '#');
  bar.append(static_cast<std::size_t>(width - filled), '.');
  return bar + "]";
}

ProgressMeter::ProgressMeter(long long total, long long done_at_start, ProgressClock clock)
    : total_(total), done_at_start_(done_at_start), clock_(std::move(clock)), start_s_(clock_()) {}

ProgressReading ProgressMeter::read(long long done) const {
  ProgressReading r;
  r.done = done;
  r.total = total_;
  r.elapsed_s = std::max(0.0, clock_() - start_s_);
  const long long counted = done - done_at_start_;
  r.rate_per_s = r.elapsed_s > 0 && counted > 0 ? static_cast<double>(counted) / r.elapsed_s : 0.0;
  r.eta_s = r.rate_per_s > 0 ? static_cast<double>(std::max(0LL, total_ - done)) / r.rate_per_s : (done >= total_ ? 0.0 : -1.0);
  return r;
}

std::string format_progress(const ProgressReading& r, std::string_view what, std::string_view detail) {
  char rate[64];
  if (r.rate_per_s >= 1.0) std::snprintf(rate, sizeof rate, "%.1f/s", r.rate_per_s);
  else if (r.rate_per_s > 0.0) std::snprintf(rate, sizeof rate, "%.1f s each", 1.0 / r.rate_per_s);
  else std::snprintf(rate, sizeof rate, "rate ?");
  std::string line = progress_bar(r.done, r.total) + " " + std::to_string(r.done) + "/" + std::to_string(r.total) + " " +
                     std::string(what) + ", " + rate + ", " + format_duration(r.elapsed_s) + " elapsed, ETA " +
                     (r.eta_s >= 0 ? format_duration(r.eta_s) : std::string("?"));
  if (!detail.empty()) line += ": " + std::string(detail);
  return line;
}

ProgressReporter::ProgressReporter(ProgressOptions options, ProgressSink sink, ProgressClock clock)
    : options_(std::move(options)),
      sink_(std::move(sink)),
      meter_(options_.total, options_.done_at_start, std::move(clock)) {}

ProgressReporter::~ProgressReporter() { finish(); }

void ProgressReporter::update(long long done, std::string_view detail) { show(meter_.read(done), detail); }

void ProgressReporter::show(const ProgressReading& reading, std::string_view detail) {
  const std::string line = format_progress(reading, options_.what, detail);
  if (!options_.redraw) {
    sink_(line + "\n");
    return;
  }
  line_open_ = reading.done < reading.total;
  sink_("\r\033[K" + line + (line_open_ ? "" : "\n"));
}

void ProgressReporter::message(std::string_view line) {
  sink_((line_open_ ? "\r\033[K" : "") + std::string(line) + "\n");
  line_open_ = false;
}

void ProgressReporter::finish() {
  if (!line_open_) return;
  sink_("\n");
  line_open_ = false;
}

void ProgressReporter::set_total(long long total) {
  options_.total = total;
  meter_.set_total(total);
}

}  // namespace pickahead
