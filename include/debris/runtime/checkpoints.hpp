#pragma once
// Checkpoints of a run (one folder per checkpoint under the run's checkpoints/): the model's
// state, the run loop's own and a copy of result.h5 as it was, so that a run stopped or killed
// anywhere continues from the newest one bit for bit. A checkpoint is written into a ".partial"
// folder and renamed when whole: a folder without the suffix is always complete.
#include <filesystem>
#include <optional>
#include <string>

#include "debris/io/result_file.hpp"
#include "debris/runtime/simulation.hpp"

namespace debris::runtime {

struct CheckpointOptions {
  bool enabled = false;
  std::filesystem::path directory;  // the run's checkpoints/ folder
  double interval = 0;              // simulated seconds between checkpoints (0: not by time)
  double wall_interval = 0;         // wall-clock seconds between checkpoints (0: not by clock)
  int keep = 2;                     // the newest `keep` are kept
  // Identifies the run's scenario (its JSON): a checkpoint of another scenario is not resumed.
  std::string fingerprint;
};

// What the run loop carries from step to step.
struct LoopState {
  double next_gauge = 0;  // simulated time of the next gauge record
  double dt = 0;          // the last step's size
  bool warned = false;    // the simulation's warning is showing
  bool first_step = true;
};

// A whole checkpoint found on disk.
struct CheckpointInfo {
  std::filesystem::path directory;
  double time = 0;
  long step = 0;
};

// Writes the checkpoint of the current state (named by the step count; one of that step that
// exists already is kept), then removes all but the newest options.keep (each renamed to
// ".removed" first, so that it vanishes whole). Throws
// std::runtime_error (e.g. no space left on device); a failed checkpoint leaves only a
// .partial folder, which the next write removes.
CheckpointInfo write_checkpoint(const CheckpointOptions& options, const Simulation& simulation,
                                const io::ResultFile& result, const LoopState& loop);

// The newest whole checkpoint of this fingerprint; `skipped` gets a line for each newer one
// that could not be used (damaged, another scenario).
std::optional<CheckpointInfo> find_checkpoint(const CheckpointOptions& options,
                                              std::string& skipped);

// Removes all of a run's checkpoints (options.directory), renamed to ".removed" first like
// the rotation's, so that readers never meet a checkpoint without its files.
void remove_checkpoints(const CheckpointOptions& options);

// Copies the checkpoint's result.h5 to `result_path` (through a temporary file and a rename)
// and loads the simulation's state; returns the loop's. The result file is then opened with
// io::ResultFile(result_path, io::ResultFile::Existing{}). Throws std::runtime_error.
LoopState restore_checkpoint(const CheckpointInfo& checkpoint, Simulation& simulation,
                             const std::filesystem::path& result_path);

}  // namespace debris::runtime
