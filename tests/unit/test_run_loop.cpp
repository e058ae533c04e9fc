// The run loop's output schedule: interval multiples, listed times and the end, merged.
#include <gtest/gtest.h>

#include <filesystem>
#include <stop_token>
#include <string>
#include <vector>

#include "debris/io/result_file.hpp"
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

namespace {

// One cell, one value; steps of 0.01 s; a warning while 0.2 <= t < 0.4 and again from 0.7.
class WarningSimulation final : public debris::runtime::Simulation {
 public:
  explicit WarningSimulation(double dt = 0.01) : dt_(dt) {}
  std::string summary() const override { return "test: one cell"; }
  double time() const override { return time_; }
  long step_count() const override { return steps_; }
  double stable_time_step() const override { return dt_; }
  void advance(double dt) override {
    time_ += dt;
    ++steps_;
  }
  debris::runtime::Diagnostics diagnostics() const override { return {{"mass", 1.0}}; }
  debris::io::Mesh mesh() const override {
    debris::io::Mesh m;
    m.nodes = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
    m.quads = {0, 1, 2, 3};
    m.field_shape = {1, 1};
    m.x = {0.5};
    m.y = {0.5};
    return m;
  }
  std::vector<debris::runtime::Field> fields() const override { return {{"h", "m", {1.0}}}; }
  bool state_is_finite() const override { return true; }
  void save_state(debris::io::CheckpointWriter& out) const override {
    out.put("time", time_);
    out.put("steps", steps_);
  }
  void load_state(const debris::io::CheckpointReader& in) override {
    in.get("time", time_);
    in.get("steps", steps_);
  }
  std::string state_warning() const override {
    return (time_ >= 0.2 - 1e-9 && time_ < 0.4 - 1e-9) || time_ >= 0.7 - 1e-9 ? "too fast" : "";
  }

 private:
  double dt_;
  double time_ = 0;
  long steps_ = 0;
};

class Logs final : public debris::runtime::RunObserver {
 public:
  void on_log(debris::runtime::LogLevel level, const std::string& text) override {
    if (level == debris::runtime::LogLevel::warning) {
      warnings.push_back(text);
      if (stop_on_warning) stop.request_stop();
    }
  }
  std::vector<std::string> warnings;
  bool stop_on_warning = false;
  std::stop_source stop;
};

}  // namespace

TEST(RunLoop, AWarningIsLoggedWhenItAppearsNotAtEveryReport) {
  const auto path = std::filesystem::temp_directory_path() / "debris_run_loop_warning.h5";
  WarningSimulation simulation;
  Logs logs;
  {
    debris::io::ResultFile result(path, {"test", simulation.summary(), "{}"});
    // Reports at every output time (0.1 s apart) and none in between (1e9 s wall interval).
    RunLoopOptions options{1.0, 0.1, {}};
    options.progress_interval_s = 1e9;
    debris::runtime::run_loop(simulation, result, options, logs, std::stop_token{});
  }
  std::filesystem::remove(path);
  std::filesystem::remove(std::filesystem::path(path).replace_extension(".xdmf"));
  // Seen at t = 0.2 and 0.3 (logged once), cleared at 0.4, back from 0.7 (logged once more).
  ASSERT_EQ(logs.warnings.size(), 2u);
  EXPECT_NE(logs.warnings[0].find("too fast"), std::string::npos) << logs.warnings[0];
  EXPECT_NE(logs.warnings[0].find("t = 0.2"), std::string::npos) << logs.warnings[0];
  EXPECT_NE(logs.warnings[1].find("t = 0.7"), std::string::npos) << logs.warnings[1];
}

TEST(RunLoop, ARunOfMoreThanTenMillionStepsIsAnnouncedAfterItsFirstStep) {
  const auto path = std::filesystem::temp_directory_path() / "debris_run_loop_steps.h5";
  WarningSimulation simulation(1e-8);  // 1e8 steps to t = 1 s
  Logs logs;
  logs.stop_on_warning = true;  // the user cancels on reading it
  debris::runtime::RunOutcome outcome;
  {
    debris::io::ResultFile result(path, {"test", simulation.summary(), "{}"});
    outcome = debris::runtime::run_loop(simulation, result, RunLoopOptions{1.0, 0.1, {}}, logs,
                                        logs.stop.get_token());
  }
  std::filesystem::remove(path);
  std::filesystem::remove(std::filesystem::path(path).replace_extension(".xdmf"));
  ASSERT_EQ(logs.warnings.size(), 1u);
  EXPECT_NE(logs.warnings[0].find("about 1e+08 steps"), std::string::npos) << logs.warnings[0];
  EXPECT_EQ(outcome, debris::runtime::RunOutcome::cancelled);
  EXPECT_EQ(simulation.step_count(), 1);
}
