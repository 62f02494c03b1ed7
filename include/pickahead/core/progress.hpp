#pragma once
// The progress line of long runs on stderr, one format for every command:
//   [#########.....................] 3/10 episodes, 45.2 s each, 2m15s elapsed, ETA 5m16s: seed 2: 14 picks
// The clock and the output are parameters, so that tests drive it without sleeping. LibTorch-free.

#include <functional>
#include <string>
#include <string_view>

namespace pickahead {

// Seconds on a monotonic clock (any origin).
using ProgressClock = std::function<double()>;
double steady_clock_seconds();

// Where the text goes (it is written as it is, "\r" and escape codes included).
using ProgressSink = std::function<void(std::string_view text)>;
// Writes to stderr and flushes.
ProgressSink stderr_sink();
// True when stderr is a terminal: progress lines are then redrawn in place.
bool stderr_is_terminal();

// "1m05s", "2h03m".
std::string format_duration(double seconds);
// "[#####.....]" for a progress line.
std::string progress_bar(long long done, long long total, int width = 30);

// Done of a total at a time: what a progress line shows.
struct ProgressReading {
  long long done = 0;
  long long total = 0;
  double elapsed_s = 0.0;
  double rate_per_s = 0.0;  // counted from the start of this process (items done before it, e.g. of a resumed run, not)
  double eta_s = -1.0;      // the rest at that rate; < 0: not known yet
};

// The rate and the time left of a count towards a total, from its construction on.
class ProgressMeter {
 public:
  // `done_at_start`: finished before (a resumed run), left out of the rate.
  explicit ProgressMeter(long long total, long long done_at_start = 0, ProgressClock clock = steady_clock_seconds);
  ProgressReading read(long long done) const;
  void set_total(long long total) { total_ = total; }

 private:
  long long total_;
  long long done_at_start_;
  ProgressClock clock_;
  double start_s_;
};

// "[bar] done/total what, rate, elapsed, ETA[: detail]".
std::string format_progress(const ProgressReading& reading, std::string_view what, std::string_view detail = {});

struct ProgressOptions {
  std::string what;          // the items counted, plural: "episodes", "actions", "rows"
  long long total = 0;
  long long done_at_start = 0;  // see ProgressMeter
  // A terminal: each line replaces the one before (\r, erase line) and the last one ends the line.
  // Otherwise (a log file) one line per update.
  bool redraw = false;
};

// A ProgressMeter and its line, written to a sink.
class ProgressReporter {
 public:
  explicit ProgressReporter(ProgressOptions options, ProgressSink sink = stderr_sink(),
                            ProgressClock clock = steady_clock_seconds);
  ~ProgressReporter();
  ProgressReporter(const ProgressReporter&) = delete;
  ProgressReporter& operator=(const ProgressReporter&) = delete;

  // The line for `done` items, measured by this reporter's meter.
  void update(long long done, std::string_view detail = {});
  // The line for a reading measured elsewhere (e.g. by a training loop's own meter).
  void show(const ProgressReading& reading, std::string_view detail = {});
  // A line of its own (a newline is added); on a terminal it replaces the progress line, which the next
  // update draws again below it.
  void message(std::string_view line);
  // Ends a redrawn line that is still open (nothing otherwise); also done on destruction.
  void finish();

  void set_total(long long total);
  const ProgressMeter& meter() const { return meter_; }
  bool redraws() const { return options_.redraw; }

 private:
  ProgressOptions options_;
  ProgressSink sink_;
  ProgressMeter meter_;
  bool line_open_ = false;  // a redrawn line without its newline yet
};

}  // namespace pickahead
