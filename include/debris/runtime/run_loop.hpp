#pragma once
// The run loop: steps a Simulation to its end time, writes snapshots at the output cadence,
// reports progress, and stops promptly when asked.
#include <filesystem>
#include <stop_token>
#include <string>
#include <vector>

#include "debris/io/result_file.hpp"
#include "debris/runtime/checkpoints.hpp"
#include "debris/runtime/simulation.hpp"

namespace debris::v1 {
class Scenario;
}

namespace debris::runtime {

struct ProgressReport {
  long step = 0;
  double sim_time = 0.0;
  double end_time = 0.0;
  double wall_seconds = 0.0;
  double dt = 0.0;
  Diagnostics diagnostics;
};

struct SnapshotReport {
  int index = 0;
  double sim_time = 0.0;
  std::vector<std::string> fields;
};

enum class LogLevel { info, warning, error };

// Receives what a run reports: the daemon's store and watchers, or the terminal.
class RunObserver {
 public:
  virtual ~RunObserver() = default;
  virtual void on_progress(const ProgressReport&) {}
  virtual void on_snapshot(const SnapshotReport&) {}
  virtual void on_log(LogLevel, const std::string&) {}
};

// cancelled: stopped for good, with a last snapshot; paused: stopped with a checkpoint (when
// checkpoints are on) to continue later.
enum class RunOutcome { completed, cancelled, paused };

struct RunLoopOptions {
  double end_time = 0.0;
  double output_interval = 0.0;
  std::vector<double> output_times;   // further snapshot times, besides the interval
  double progress_interval_s = 0.25;  // wall seconds between progress reports
  // Simulated time between gauge records (at t = 0, then after the first step at or past each
  // multiple); 0: output_interval / 10.
  double gauge_interval = 0.0;
  CheckpointOptions checkpoints = {};  // off by default
};

// End time and output cadence of a scenario.
RunLoopOptions loop_options(const v1::Scenario& scenario);

// The snapshot times after t = 0, sorted and merged: every output_interval, the listed
// output_times, and end_time.
std::vector<double> output_schedule(const RunLoopOptions& options);

// Throws std::runtime_error when the state stops being finite. `stop` cancels (a last snapshot
// is written); `pause` stops with a checkpoint. `resumed`: the loop state of the checkpoint the
// simulation and the result file were restored from (nothing is written again up to it).
RunOutcome run_loop(Simulation& simulation, io::ResultFile& result, const RunLoopOptions& options,
                    RunObserver& observer, std::stop_token stop, std::stop_token pause = {},
                    const LoopState* resumed = nullptr);

// The whole run in `directory`: scenario.json, result.h5 and result.xdmf. A `resumable` run
// (the daemon's) also writes checkpoints/ as its scenario says (removed once it has finished)
// and, when its folder holds a checkpoint of this scenario, continues from the newest one.
RunOutcome run_scenario(const v1::Scenario& scenario, const std::filesystem::path& directory,
                        const std::string& run_id, RunObserver& observer, std::stop_token stop,
                        std::stop_token pause = {}, bool resumable = false);

}  // namespace debris::runtime
