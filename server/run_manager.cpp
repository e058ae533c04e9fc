#include "run_manager.hpp"

#include <omp.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <random>

#include "debris/core/error.hpp"
#include "debris/runtime/events.hpp"

namespace debris::server {

namespace {

std::string new_run_id() {
  static std::mutex m;
  static std::mt19937_64 rng{std::random_device{}()};
  std::lock_guard lock(m);
  static const char* hex = "0123456789abcdef";
  std::string id = "r";
  auto bits = rng();
  for (int i = 0; i < 12; ++i, bits >>= 4) id += hex[bits & 15];
  return id;
}

// What a running run reports: the store first, then the watchers, and the run's log file.
class StoreObserver : public runtime::RunObserver {
 public:
  // `announced`: snapshots already announced by an earlier attempt; a resumed run writes some
  // of them again, identical, and they are not announced twice.
  StoreObserver(RunManager& manager, std::string id, const std::filesystem::path& log,
                int announced)
      : manager_(manager),
        id_(std::move(id)),
        announced_(announced),
        result_(log.parent_path() / "result.h5"),
        log_(log, std::ios::app) {}

  void on_progress(const runtime::ProgressReport& p) override {
    v1::RunEvent event;
    *event.mutable_progress() = runtime::to_proto(p);
    publish(std::move(event));
  }
  void on_snapshot(const runtime::SnapshotReport& s) override {
    v1::RunEvent event;
    auto* snap = event.mutable_snapshot();
    snap->set_index(s.index);
    snap->set_sim_time(s.sim_time);
    for (const auto& f : s.fields) snap->add_fields(f);
    // The result file's growth since the last snapshot (the metrics' bytes written).
    std::error_code ec;
    const auto size = static_cast<long long>(std::filesystem::file_size(result_, ec));
    if (!ec) {
      manager_.metrics().add_bytes_written(size - result_bytes_);
      result_bytes_ = size;
    }
    if (s.index < announced_) return;
    publish(std::move(event));
  }
  void on_log(runtime::LogLevel level, const std::string& text) override {
    v1::RunEvent event;
    event.mutable_log()->set_level(level == runtime::LogLevel::error     ? v1::LogLine::ERROR
                                   : level == runtime::LogLevel::warning ? v1::LogLine::WARNING
                                                                         : v1::LogLine::INFO);
    event.mutable_log()->set_text(text);
    log_ << text << std::endl;
    spdlog::info("run {}: {}", id_, text);
    publish(std::move(event));
  }

 private:
  void publish(v1::RunEvent event) {
    manager_.store().append_event(id_, std::move(event));
    manager_.notify_change();
  }
  RunManager& manager_;
  std::string id_;
  int announced_;
  std::filesystem::path result_;
  long long result_bytes_ = 0;
  std::ofstream log_;
};

}  // namespace

RunManager::RunManager(Store& store, std::filesystem::path runs_dir, int workers,
                       int threads_per_run, double max_wall_seconds, double delete_finished_after)
    : store_(store),
      runs_dir_(std::move(runs_dir)),
      worker_count_(workers),
      threads_per_run_(threads_per_run),
      max_wall_seconds_(max_wall_seconds),
      delete_finished_after_(delete_finished_after) {}

RunManager::~RunManager() { stop(); }

void RunManager::start() {
  for (int i = 0; i < worker_count_; ++i)
    workers_.emplace_back([this](std::stop_token stop) { worker_loop(stop); });
  if (delete_finished_after_ > 0)
    janitor_ = std::jthread([this](std::stop_token stop) { janitor_loop(stop); });
}

void RunManager::janitor_loop(std::stop_token stop) {
  std::mutex m;
  std::condition_variable_any tick;
  while (!stop.stop_requested()) {
    const auto cutoff = now_unix_ms() - static_cast<long long>(1000.0 * delete_finished_after_);
    for (const auto& id : store_.finished_before(cutoff)) {
      try {
        remove(id);
        spdlog::info("run {} removed: finished more than {} s ago", id, delete_finished_after_);
      } catch (const std::exception& e) {
        spdlog::warn("run {} not removed: {}", id, e.what());
      }
    }
    // Every minute, or sooner when the age itself is shorter (tests).
    const auto period = std::chrono::milliseconds(
        static_cast<long long>(std::min(60.0, std::max(0.2, delete_finished_after_ / 4)) * 1000));
    std::unique_lock lock(m);
    tick.wait_for(lock, stop, period, [] { return false; });
  }
}

void RunManager::stop() {
  {
    std::lock_guard lock(mutex_);
    for (auto& w : workers_) w.request_stop();
    for (auto& [id, control] : running_) control.pause.request_stop();
  }
  work_.notify_all();
  workers_.clear();  // joins
  if (janitor_.joinable()) {
    janitor_.request_stop();
    janitor_.join();
  }
}

v1::Run RunManager::submit(const v1::Scenario& scenario, const std::string& owner) {
  v1::Run run;
  run.set_id(new_run_id());
  run.set_name(scenario.name());
  run.set_owner(owner);
  run.set_created_unix_ms(now_unix_ms());
  run.set_result_dir(run_dir(run.id()).string());
  *run.mutable_scenario() = scenario;
  auto stored = store_.insert_run(run);
  spdlog::info("run {} queued ({})", stored.id(), scenario.name());
  {
    std::lock_guard lock(mutex_);
    ++submissions_;
    ++version_;
  }
  change_.notify_all();
  work_.notify_one();
  return stored;
}

v1::Run RunManager::cancel(const std::string& id) {
  std::lock_guard lock(mutex_);
  auto run = store_.get_run(id);
  if (!run) throw std::out_of_range("no run " + id);
  if (is_final(run->state()))
    throw std::logic_error("run " + id + " has already finished (" +
                           v1::RunState_Name(run->state()) + ")");
  if (run->state() == v1::QUEUED) {
    auto cancelled = store_.set_state(id, v1::CANCELLED, "cancelled before it started");
    change_.notify_all();
    ++version_;
    return cancelled;
  }
  if (auto it = running_.find(id); it != running_.end()) it->second.cancel.request_stop();
  return *run;
}

void RunManager::remove(const std::string& id) {
  std::lock_guard lock(mutex_);
  auto run = store_.get_run(id);
  if (!run) throw std::out_of_range("no run " + id);
  if (!is_final(run->state()))
    throw std::logic_error("run " + id + " is " + v1::RunState_Name(run->state()) +
                           "; cancel it first");
  store_.delete_run(id);
  std::error_code ec;
  std::filesystem::remove_all(run_dir(id), ec);
  ++version_;
  change_.notify_all();
}

unsigned long RunManager::version() {
  std::lock_guard lock(mutex_);
  return version_;
}

void RunManager::notify_change() {
  {
    std::lock_guard lock(mutex_);
    ++version_;
  }
  change_.notify_all();
}

void RunManager::wait_for_change(unsigned long seen, std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  change_.wait_for(lock, timeout, [&] { return version_ != seen; });
}

void RunManager::worker_loop(std::stop_token stop) {
  if (threads_per_run_ > 0) omp_set_num_threads(threads_per_run_);
  while (!stop.stop_requested()) {
    std::optional<v1::Run> run;
    RunControl control;
    {
      std::unique_lock lock(mutex_);
      run = store_.claim_next_queued();
      if (!run) {
        const auto seen = submissions_;
        work_.wait_for(lock, stop, std::chrono::seconds(1), [&] { return submissions_ != seen; });
        continue;
      }
      running_.emplace(run->id(), control);
      ++version_;
    }
    change_.notify_all();
    execute(*run, control);
    {
      std::lock_guard lock(mutex_);
      running_.erase(run->id());
    }
  }
}

void RunManager::execute(const v1::Run& run, RunControl control) {
  const auto dir = run_dir(run.id());
  std::error_code ec;
  std::filesystem::remove(dir / "result.h5", ec);
  std::filesystem::remove(dir / "result.xdmf", ec);
  std::filesystem::create_directories(dir, ec);
  StoreObserver observer(*this, run.id(), dir / "run.log", run.snapshots());
  const auto start = std::chrono::steady_clock::now();
  v1::RunState state = v1::FAILED;
  std::string message;
  // The wall-time limit: a watchdog that stops the run once it has run that long.
  std::atomic<bool> over_time{false};
  std::jthread watchdog;
  if (max_wall_seconds_ > 0) {
    watchdog = std::jthread([&, stop = control.cancel](std::stop_token done) mutable {
      std::mutex m;
      std::condition_variable_any never;
      std::unique_lock lock(m);
      const auto limit = std::chrono::duration<double>(max_wall_seconds_);
      never.wait_for(lock, done, std::chrono::duration_cast<std::chrono::milliseconds>(limit),
                     [] { return false; });
      if (done.stop_requested()) return;
      over_time = true;
      stop.request_stop();
    });
  }
  try {
    observer.on_log(runtime::LogLevel::info,
                    "attempt " + std::to_string(run.attempts()) + " started with " +
                        std::to_string(omp_get_max_threads()) + " threads");
    const auto outcome =
        runtime::run_scenario(run.scenario(), dir, run.id(), observer, control.cancel.get_token(),
                              control.pause.get_token(), /*resumable=*/true);
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (outcome == runtime::RunOutcome::completed) {
      state = v1::SUCCEEDED;
      message = "finished in " + std::to_string(wall) + " s";
    } else if (outcome == runtime::RunOutcome::paused) {
      state = v1::QUEUED;
      message =
          run.scenario().checkpoints().has_enabled() && !run.scenario().checkpoints().enabled()
              ? "the daemon stopped during the run; queued again, to start from t = 0 "
                "(checkpoints are off)"
              : "the daemon stopped during the run; queued again, to resume from the "
                "checkpoint it wrote";
    } else if (over_time) {
      message = "stopped by the wall-time limit of " + std::to_string(max_wall_seconds_) +
                " s (--max-wall-time); results so far kept";
    } else {
      state = v1::CANCELLED;
      message = "cancelled by request; partial results kept";
    }
  } catch (const ScenarioError& e) {
    message = std::string("invalid scenario: ") + e.what();
  } catch (const std::exception& e) {
    message = e.what();
  }
  if (state == v1::FAILED) observer.on_log(runtime::LogLevel::error, message);
  if (state != v1::QUEUED)
    metrics_.run_finished(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  store_.set_state(run.id(), state, message);
  spdlog::info("run {} {}: {}", run.id(), v1::RunState_Name(state), message);
  notify_change();
}

}  // namespace debris::server
