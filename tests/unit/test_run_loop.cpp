// The run loop's output schedule: interval multiples, listed times and the end, merged.
#include <gtest/gtest.h>

#include "debris/runtime/run_loop.hpp"

using debris::runtime::output_schedule;
using debris::runtime::RunLoopOptions;

TEST(RunLoop, ScheduleMergesIntervalListedTimesAndEnd) {
  const auto t = output_schedule(RunLoopOptions{1.5, 0.5, {0.32, 0.10, 0.5, 1.5}});
  EXPECT_EQ(t, (std::vector<double>{0.10, 0.32, 0.5, 1.0, 1.5}));
}

TEST(RunLoop, ScheduleEndsAtEndTimeWhenTheIntervalDoesNotDivideIt) {
  const auto t = output_schedule(RunLoopOptions{1.0, 0.3, {}});
  ASSERT_EQ(t.size(), 4u);
  EXPECT_DOUBLE_EQ(t[2], 0.9);
  EXPECT_EQ(t.back(), 1.0);
}

TEST(RunLoop, ScheduleMergesRoundOffDuplicates) {
  // 1.5 / 0.05 = 30.000000000000004: the 31st multiple is clamped to 1.5 and merged.
  const auto t = output_schedule(RunLoopOptions{1.5, 0.05, {}});
  EXPECT_EQ(t.size(), 30u);
  EXPECT_EQ(t.back(), 1.5);
}
