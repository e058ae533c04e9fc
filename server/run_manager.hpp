#pragma once
// The queue and the workers: N runs at once, the rest in submission order; each run's
// progress goes to the store (committed first) and then wakes every watcher.
#include <condition_variable>
#include <filesystem>
#include <map>
#include <mutex>
#include <stop_token>
#include <string>
#include <thread>
#include <vector>

#include "metrics.hpp"
#include "store.hpp"

namespace debris::server {

class RunManager {
 public:
  // max_wall_seconds > 0: a run running longer is stopped and FAILED with its results kept;
  // delete_finished_after > 0: finished runs older than that (s) are removed, checked every
  // minute.
  RunManager(Store& store, std::filesystem::path runs_dir, int workers, int threads_per_run,
             double max_wall_seconds = 0, double delete_finished_after = 0);
  ~RunManager();
  void start();
  // Stops the workers; runs in progress write a checkpoint and are queued again, to resume
  // from it at the next start.
  void stop();

  // Queues a validated scenario for `owner`.
  v1::Run submit(const v1::Scenario& scenario, const std::string& owner);
  // Cancels a queued run at once, a running one at its next step. Throws std::out_of_range
  // (no such run) or std::logic_error (already finished).
  v1::Run cancel(const std::string& id);
  // Removes a finished run and its folder; same exceptions as cancel.
  void remove(const std::string& id);

  // A counter that grows with every event; wait_for_change returns once it passes `seen`.
  unsigned long version();
  void wait_for_change(unsigned long seen, std::chrono::milliseconds timeout);
  void notify_change();

  std::filesystem::path run_dir(const std::string& id) const { return runs_dir_ / id; }
  Store& store() { return store_; }
  RunMetrics& metrics() { return metrics_; }

 private:
  void worker_loop(std::stop_token stop);
  // A running run's two ways to stop: cancel (final, a last snapshot) and pause (a checkpoint,
  // queued again).
  struct RunControl {
    std::stop_source cancel, pause;
  };
  void execute(const v1::Run& run, RunControl control);
  // Removes the finished runs older than delete_finished_after_, until stopped.
  void janitor_loop(std::stop_token stop);

  Store& store_;
  RunMetrics metrics_;
  std::filesystem::path runs_dir_;
  int worker_count_;
  int threads_per_run_;
  double max_wall_seconds_, delete_finished_after_;

  std::mutex mutex_;
  std::condition_variable_any work_;
  std::condition_variable change_;
  unsigned long version_ = 0;
  unsigned long submissions_ = 0;
  std::map<std::string, RunControl> running_;
  std::vector<std::jthread> workers_;
  std::jthread janitor_;
};

}  // namespace debris::server
