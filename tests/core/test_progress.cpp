// The progress line with a fake clock and a string as its output.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "pickahead/core/progress.hpp"

namespace pickahead {
namespace {

struct Fake {
  double now = 100.0;
  std::string out;
  ProgressClock clock() {
    return [this] { return now; };
  }
  ProgressSink sink() {
    return [this](std::string_view text) { out += text; };
  }
};

TEST(Progress, FormatsDurationsAndBars) {
  EXPECT_EQ(format_duration(0), "0m00s");
  EXPECT_EQ(format_duration(65.9), "1m05s");
  EXPECT_EQ(format_duration(3600 * 2 + 180), "2h03m");
  EXPECT_EQ(progress_bar(0, 10, 10), "[..........]");
  EXPECT_EQ(progress_bar(3, 10, 10), "[###.......]");
  EXPECT_EQ(progress_bar(12, 10, 10), "[##########]");
  EXPECT_EQ(progress_bar(0, 0, 4), "[####]");  // nothing to do is done
}

TEST(Progress, MeterMeasuresRateAndTimeLeft) {
  Fake fake;
  ProgressMeter meter(10, 0, fake.clock());
  ProgressReading r = meter.read(0);
  EXPECT_EQ(r.elapsed_s, 0.0);
  EXPECT_EQ(r.rate_per_s, 0.0);
  EXPECT_LT(r.eta_s, 0.0);  // not known yet
  fake.now += 20.0;
  r = meter.read(4);
  EXPECT_DOUBLE_EQ(r.elapsed_s, 20.0);
  EXPECT_DOUBLE_EQ(r.rate_per_s, 0.2);
  EXPECT_DOUBLE_EQ(r.eta_s, 30.0);
  fake.now += 30.0;
  EXPECT_DOUBLE_EQ(meter.read(10).eta_s, 0.0);
}

TEST(Progress, ResumedItemsAreLeftOutOfTheRate) {
  Fake fake;
  ProgressMeter meter(10, 6, fake.clock());  // 6 done by an earlier run
  fake.now += 10.0;
  const ProgressReading r = meter.read(8);
  EXPECT_DOUBLE_EQ(r.rate_per_s, 0.2);
  EXPECT_DOUBLE_EQ(r.eta_s, 10.0);
}

TEST(Progress, OneLinePerUpdateInALog) {
  Fake fake;
  {
    ProgressReporter progress({"episodes", 4, 0, false}, fake.sink(), fake.clock());
    fake.now += 90.0;
    progress.update(1, "seed 7: 14 picks");
    fake.now += 90.0;
    progress.update(2);
  }
  EXPECT_EQ(fake.out,
            "[#######.......................] 1/4 episodes, 90.0 s each, 1m30s elapsed, ETA 4m30s: seed 7: 14 picks\n"
            "[###############...............] 2/4 episodes, 90.0 s each, 3m00s elapsed, ETA 3m00s\n");
}

TEST(Progress, RedrawsOnATerminalAndEndsTheLastLine) {
  Fake fake;
  ProgressReporter progress({"actions", 2, 0, true}, fake.sink(), fake.clock());
  fake.now += 0.5;
  progress.update(1);
  EXPECT_EQ(fake.out, "\r\033[K[###############...............] 1/2 actions, 2.0/s, 0m00s elapsed, ETA 0m00s");
  fake.out.clear();
  progress.message("retrained");  // replaces the open line
  EXPECT_EQ(fake.out, "\r\033[Kretrained\n");
  fake.out.clear();
  progress.finish();  // nothing open
  EXPECT_EQ(fake.out, "");
  fake.now += 0.5;
  progress.update(2);
  EXPECT_EQ(fake.out, "\r\033[K[##############################] 2/2 actions, 2.0/s, 0m01s elapsed, ETA 0m00s\n");
}

TEST(Progress, FinishEndsAnOpenLineOnce) {
  Fake fake;
  {
    ProgressReporter progress({"rows", 3, 0, true}, fake.sink(), fake.clock());
    fake.now += 1.0;
    progress.update(1);
    progress.finish();
    progress.finish();
  }  // and not again on destruction
  EXPECT_EQ(std::count(fake.out.begin(), fake.out.end(), '\n'), 1);
  EXPECT_EQ(fake.out.back(), '\n');
}

TEST(Progress, ShowsAReadingMeasuredElsewhere) {
  Fake fake;
  ProgressReporter progress({"steps", 0, 0, false}, fake.sink(), fake.clock());
  progress.show({50, 200, 25.0, 2.0, 75.0}, "epoch 1/4");
  EXPECT_EQ(fake.out, "[#######.......................] 50/200 steps, 2.0/s, 0m25s elapsed, ETA 1m15s: epoch 1/4\n");
}

}  // namespace
}  // namespace pickahead
