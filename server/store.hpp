#pragma once
// The persistent state of the daemon: runs and their events in SQLite (WAL). Every change
// is committed before the caller announces it. One connection, serialised by a mutex.
#include <sqlite3.h>

#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "debris/v1/service.pb.h"

namespace debris::server {

class Store {
 public:
  explicit Store(const std::filesystem::path& database);
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  // Inserts a new QUEUED run (id, name, scenario, created set by the caller) and its first
  // state event; returns the run as stored.
  v1::Run insert_run(const v1::Run& run);
  std::optional<v1::Run> get_run(const std::string& id);
  // Runs in submission order after the cursor `after` (0: from the start), of one owner
  // unless `owner` is null.
  std::vector<v1::Run> list_runs(v1::RunState state, long after, int limit, long* last_cursor,
                                 const std::string* owner = nullptr);
  // The oldest QUEUED run, now RUNNING with attempts + 1 (and the state event), if any.
  std::optional<v1::Run> claim_next_queued();
  // Changes the state (and message, finish time for final states) and appends the event.
  v1::Run set_state(const std::string& id, v1::RunState state, const std::string& message);
  // Appends a progress, snapshot or log event and updates the run's summary fields.
  void append_event(const std::string& id, v1::RunEvent event);
  std::vector<v1::RunEvent> events_after(const std::string& id, long after_seq, int limit);
  // Runs RUNNING when the daemon stopped: re-queued (attempts below max) or FAILED.
  std::vector<v1::Run> recover_interrupted(int max_attempts);
  bool delete_run(const std::string& id);
  long count_runs(v1::RunState state);
  // QUEUED and RUNNING runs of one owner.
  long count_active(const std::string& owner);
  // Finished runs (SUCCEEDED, FAILED, CANCELLED) that finished before `unix_ms`.
  std::vector<std::string> finished_before(long long unix_ms);

 private:
  void exec(const char* sql);
  std::optional<v1::Run> get_run_locked(const std::string& id);
  void write_run_locked(const v1::Run& run);
  long append_event_locked(const std::string& id, v1::RunEvent& event);

  std::mutex mutex_;
  sqlite3* db_ = nullptr;
};

bool is_final(v1::RunState state);
long long now_unix_ms();

}  // namespace debris::server
