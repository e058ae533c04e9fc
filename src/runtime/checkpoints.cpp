#include "debris/runtime/checkpoints.hpp"

#include <algorithm>
#include <cstdio>
#include <vector>

namespace debris::runtime {

namespace {

namespace fs = std::filesystem;

constexpr const char* state_file = "state.ckpt";
constexpr const char* result_copy = "result.h5";
constexpr const char* partial_suffix = ".partial";
constexpr const char* removed_suffix = ".removed";

// Checkpoint folders are named by the step count, zero-padded, so that names sort by step.
std::string checkpoint_name(long step) {
  char name[32];
  std::snprintf(name, sizeof name, "%012ld", step);
  return name;
}

// Removes `path` whole for readers: renamed to ".removed" first (a leftover of that name goes
// before), then deleted; deleted in place if it cannot be renamed.
void remove_whole(const fs::path& path) {
  fs::path removed = path;
  removed += removed_suffix;
  std::error_code ec;
  fs::remove_all(removed, ec);
  fs::rename(path, removed, ec);
  fs::remove_all(ec ? path : removed, ec);
}

// The whole checkpoints in `directory`, newest first.
std::vector<fs::path> checkpoint_folders(const fs::path& directory) {
  std::vector<fs::path> folders;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(directory, ec)) {
    const std::string name = entry.path().filename().string();
    if (entry.is_directory() && name.size() == 12 &&
        name.find_first_not_of("0123456789") == std::string::npos)
      folders.push_back(entry.path());
  }
  std::sort(folders.rbegin(), folders.rend());
  return folders;
}

}  // namespace

CheckpointInfo write_checkpoint(const CheckpointOptions& options, const Simulation& simulation,
                                const io::ResultFile& result, const LoopState& loop) {
  fs::create_directories(options.directory);
  // Leftovers of a checkpoint that failed half-way, or of a removal cut short.
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(options.directory, ec))
    if (entry.path().extension() == partial_suffix || entry.path().extension() == removed_suffix)
      fs::remove_all(entry.path(), ec);
  const CheckpointInfo info{options.directory / checkpoint_name(simulation.step_count()),
                            simulation.time(), simulation.step_count()};
  if (!fs::exists(info.directory)) {
    fs::path partial = info.directory;
    partial += partial_suffix;
    fs::create_directories(partial);
    io::CheckpointWriter out;
    out.put("run/fingerprint", options.fingerprint);
    out.put("run/time", simulation.time());
    out.put("run/step", simulation.step_count());
    out.put("loop/next_gauge", loop.next_gauge);
    out.put("loop/dt", loop.dt);
    out.put("loop/warned", loop.warned);
    out.put("loop/first_step", loop.first_step);
    simulation.save_state(out);
    result.copy_to(partial / result_copy);
    out.write(partial / state_file);
    fs::rename(partial, info.directory);
  }
  const auto folders = checkpoint_folders(options.directory);
  // An old checkpoint is renamed first, so that it vanishes whole for readers.
  for (std::size_t k = static_cast<std::size_t>(std::max(options.keep, 1)); k < folders.size();
       ++k) {
    remove_whole(folders[k]);
  }
  return info;
}

void remove_checkpoints(const CheckpointOptions& options) { remove_whole(options.directory); }

std::optional<CheckpointInfo> find_checkpoint(const CheckpointOptions& options,
                                              std::string& skipped) {
  for (const auto& folder : checkpoint_folders(options.directory)) {
    try {
      const io::CheckpointReader in(folder / state_file);
      if (in.text("run/fingerprint") != options.fingerprint) {
        skipped += "checkpoint " + folder.filename().string() + " is of another scenario; ";
        continue;
      }
      if (!fs::exists(folder / result_copy)) {
        skipped += "checkpoint " + folder.filename().string() + " has no result.h5; ";
        continue;
      }
      return CheckpointInfo{folder, in.value<double>("run/time"), in.value<long>("run/step")};
    } catch (const std::exception& e) {
      skipped += std::string(e.what()) + "; ";
    }
  }
  return std::nullopt;
}

LoopState restore_checkpoint(const CheckpointInfo& checkpoint, Simulation& simulation,
                             const fs::path& result_path) {
  const io::CheckpointReader in(checkpoint.directory / state_file);
  simulation.load_state(in);
  fs::path tmp = result_path;
  tmp += ".restoring";
  fs::copy_file(checkpoint.directory / result_copy, tmp, fs::copy_options::overwrite_existing);
  fs::rename(tmp, result_path);
  LoopState loop;
  in.get("loop/next_gauge", loop.next_gauge);
  in.get("loop/dt", loop.dt);
  in.get("loop/warned", loop.warned);
  in.get("loop/first_step", loop.first_step);
  return loop;
}

}  // namespace debris::runtime
