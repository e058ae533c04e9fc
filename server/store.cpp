#include "store.hpp"

#include <chrono>
#include <stdexcept>

namespace debris::server {

namespace {

// A prepared statement, finalised at scope exit.
class Statement {
 public:
  Statement(sqlite3* db, const char* sql) : db_(db) {
    if (sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr) != SQLITE_OK)
      throw std::runtime_error(std::string("sqlite prepare: ") + sqlite3_errmsg(db));
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& bind(int i, long long v) {
    sqlite3_bind_int64(stmt_, i, v);
    return *this;
  }
  Statement& bind(int i, const std::string& v) {
    sqlite3_bind_text(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Statement& bind_blob(int i, const std::string& v) {
    sqlite3_bind_blob(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  // True while a row is available.
  bool step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw std::runtime_error(std::string("sqlite step: ") + sqlite3_errmsg(db_));
  }
  long long integer(int col) { return sqlite3_column_int64(stmt_, col); }
  std::string blob(int col) {
    const auto* data = static_cast<const char*>(sqlite3_column_blob(stmt_, col));
    return data ? std::string(data, static_cast<size_t>(sqlite3_column_bytes(stmt_, col)))
                : std::string();
  }

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
};

// BEGIN IMMEDIATE ... COMMIT, rolled back if an exception leaves the scope.
class Transaction {
 public:
  explicit Transaction(sqlite3* db) : db_(db) { run("BEGIN IMMEDIATE"); }
  ~Transaction() {
    if (!done_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  void commit() {
    run("COMMIT");
    done_ = true;
  }

 private:
  void run(const char* sql) {
    char* error = nullptr;
    if (sqlite3_exec(db_, sql, nullptr, nullptr, &error) != SQLITE_OK) {
      std::string text = error ? error : "unknown";
      sqlite3_free(error);
      throw std::runtime_error(std::string("sqlite ") + sql + ": " + text);
    }
  }
  sqlite3* db_;
  bool done_ = false;
};

v1::Run parse_run(const std::string& bytes) {
  v1::Run run;
  if (!run.ParseFromString(bytes)) throw std::runtime_error("store: corrupt run record");
  return run;
}

}  // namespace

bool is_final(v1::RunState state) {
  return state == v1::SUCCEEDED || state == v1::FAILED || state == v1::CANCELLED;
}

long long now_unix_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

Store::Store(const std::filesystem::path& database) {
  if (sqlite3_open(database.c_str(), &db_) != SQLITE_OK) {
    std::string error = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    throw std::runtime_error("cannot open " + database.string() + ": " + error);
  }
  sqlite3_busy_timeout(db_, 5000);
  exec("PRAGMA journal_mode=WAL");
  exec("PRAGMA synchronous=FULL");
  // runs.record is the serialised v1::Run (without the event log); state is a column for
  // filtering and the queue order is the rowid (submission order).
  exec(
      "CREATE TABLE IF NOT EXISTS runs ("
      " seq INTEGER PRIMARY KEY AUTOINCREMENT, id TEXT UNIQUE NOT NULL,"
      " state INTEGER NOT NULL, record BLOB NOT NULL)");
  exec("CREATE INDEX IF NOT EXISTS runs_state ON runs(state, seq)");
  // The owner column (stores from before access control have none: their runs are the
  // admin's, owner '').
  bool has_owner = false;
  {
    Statement q(db_, "PRAGMA table_info(runs)");
    while (q.step()) has_owner = has_owner || q.blob(1) == "owner";
  }
  if (!has_owner) exec("ALTER TABLE runs ADD COLUMN owner TEXT NOT NULL DEFAULT ''");
  exec(
      "CREATE TABLE IF NOT EXISTS events ("
      " run_id TEXT NOT NULL, seq INTEGER NOT NULL, event BLOB NOT NULL,"
      " PRIMARY KEY(run_id, seq))");
}

Store::~Store() { sqlite3_close(db_); }

void Store::exec(const char* sql) {
  char* error = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &error) != SQLITE_OK) {
    std::string text = error ? error : "unknown";
    sqlite3_free(error);
    throw std::runtime_error(std::string("sqlite: ") + text);
  }
}

std::optional<v1::Run> Store::get_run_locked(const std::string& id) {
  Statement q(db_, "SELECT record FROM runs WHERE id = ?");
  q.bind(1, id);
  if (!q.step()) return std::nullopt;
  return parse_run(q.blob(0));
}

void Store::write_run_locked(const v1::Run& run) {
  Statement q(db_, "UPDATE runs SET state = ?, record = ? WHERE id = ?");
  q.bind(1, run.state()).bind_blob(2, run.SerializeAsString()).bind(3, run.id());
  q.step();
}

long Store::append_event_locked(const std::string& id, v1::RunEvent& event) {
  auto run = get_run_locked(id);
  if (!run) throw std::out_of_range("no run " + id);
  event.set_seq(run->last_event_seq() + 1);
  if (event.time_unix_ms() == 0) event.set_time_unix_ms(now_unix_ms());
  run->set_last_event_seq(event.seq());
  if (event.has_progress()) *run->mutable_progress() = event.progress();
  if (event.has_snapshot()) run->set_snapshots(event.snapshot().index() + 1);
  if (event.has_state()) {
    run->set_state(event.state().state());
    run->set_message(event.state().message());
    if (event.state().state() == v1::RUNNING) {
      run->set_started_unix_ms(event.time_unix_ms());
      run->set_attempts(run->attempts() + 1);
    }
    if (is_final(event.state().state())) run->set_finished_unix_ms(event.time_unix_ms());
  }
  Statement q(db_, "INSERT INTO events(run_id, seq, event) VALUES (?, ?, ?)");
  q.bind(1, id).bind(2, event.seq()).bind_blob(3, event.SerializeAsString());
  q.step();
  write_run_locked(*run);
  return event.seq();
}

v1::Run Store::insert_run(const v1::Run& run) {
  std::lock_guard lock(mutex_);
  Transaction tx(db_);
  v1::Run stored = run;
  stored.set_state(v1::QUEUED);
  stored.set_last_event_seq(0);
  {
    Statement q(db_, "INSERT INTO runs(id, state, record, owner) VALUES (?, ?, ?, ?)");
    q.bind(1, stored.id()).bind(2, stored.state()).bind_blob(3, stored.SerializeAsString());
    q.bind(4, stored.owner());
    q.step();
  }
  v1::RunEvent event;
  event.mutable_state()->set_state(v1::QUEUED);
  append_event_locked(stored.id(), event);
  tx.commit();
  return *get_run_locked(stored.id());
}

std::optional<v1::Run> Store::get_run(const std::string& id) {
  std::lock_guard lock(mutex_);
  return get_run_locked(id);
}

std::vector<v1::Run> Store::list_runs(v1::RunState state, long after, int limit, long* last_cursor,
                                      const std::string* owner) {
  std::lock_guard lock(mutex_);
  // ?2 = 0: any state; ?3 = 0: any owner.
  Statement q(db_,
              "SELECT seq, record FROM runs WHERE seq > ?1 AND (?2 = 0 OR state = ?2) AND "
              "(?3 = 0 OR owner = ?4) ORDER BY seq LIMIT ?5");
  q.bind(1, after).bind(2, state).bind(3, owner ? 1 : 0).bind(4, owner ? *owner : "");
  q.bind(5, limit);
  std::vector<v1::Run> runs;
  *last_cursor = 0;
  while (q.step()) {
    *last_cursor = q.integer(0);
    runs.push_back(parse_run(q.blob(1)));
  }
  return runs;
}

std::optional<v1::Run> Store::claim_next_queued() {
  std::lock_guard lock(mutex_);
  Transaction tx(db_);
  std::string id;
  {
    Statement q(db_, "SELECT id FROM runs WHERE state = ? ORDER BY seq LIMIT 1");
    q.bind(1, v1::QUEUED);
    if (!q.step()) return std::nullopt;
    id = q.blob(0);
  }
  v1::RunEvent event;
  event.mutable_state()->set_state(v1::RUNNING);
  append_event_locked(id, event);
  tx.commit();
  return get_run_locked(id);
}

v1::Run Store::set_state(const std::string& id, v1::RunState state, const std::string& message) {
  std::lock_guard lock(mutex_);
  Transaction tx(db_);
  v1::RunEvent event;
  event.mutable_state()->set_state(state);
  event.mutable_state()->set_message(message);
  append_event_locked(id, event);
  tx.commit();
  return *get_run_locked(id);
}

void Store::append_event(const std::string& id, v1::RunEvent event) {
  std::lock_guard lock(mutex_);
  Transaction tx(db_);
  append_event_locked(id, event);
  tx.commit();
}

std::vector<v1::RunEvent> Store::events_after(const std::string& id, long after_seq, int limit) {
  std::lock_guard lock(mutex_);
  Statement q(db_, "SELECT event FROM events WHERE run_id = ? AND seq > ? ORDER BY seq LIMIT ?");
  q.bind(1, id).bind(2, after_seq).bind(3, limit);
  std::vector<v1::RunEvent> events;
  while (q.step()) {
    v1::RunEvent event;
    if (!event.ParseFromString(q.blob(0))) throw std::runtime_error("store: corrupt event");
    events.push_back(std::move(event));
  }
  return events;
}

std::vector<v1::Run> Store::recover_interrupted(int max_attempts) {
  std::lock_guard lock(mutex_);
  Transaction tx(db_);
  std::vector<std::string> ids;
  {
    Statement q(db_, "SELECT id FROM runs WHERE state = ? ORDER BY seq");
    q.bind(1, v1::RUNNING);
    while (q.step()) ids.push_back(q.blob(0));
  }
  std::vector<v1::Run> recovered;
  for (const auto& id : ids) {
    const auto run = get_run_locked(id);
    v1::RunEvent event;
    if (run->attempts() < max_attempts) {
      event.mutable_state()->set_state(v1::QUEUED);
      event.mutable_state()->set_message(
          "the daemon stopped during attempt " + std::to_string(run->attempts()) +
          "; the run is queued again and resumes from its newest checkpoint "
          "(from t = 0 if it has none)");
    } else {
      event.mutable_state()->set_state(v1::FAILED);
      event.mutable_state()->set_message("the daemon stopped during each of " +
                                         std::to_string(run->attempts()) +
                                         " attempts; not retried again");
    }
    append_event_locked(id, event);
    recovered.push_back(*get_run_locked(id));
  }
  tx.commit();
  return recovered;
}

bool Store::delete_run(const std::string& id) {
  std::lock_guard lock(mutex_);
  Transaction tx(db_);
  {
    Statement q(db_, "DELETE FROM events WHERE run_id = ?");
    q.bind(1, id);
    q.step();
  }
  Statement q(db_, "DELETE FROM runs WHERE id = ?");
  q.bind(1, id);
  q.step();
  const bool deleted = sqlite3_changes(db_) > 0;
  tx.commit();
  return deleted;
}

long Store::count_active(const std::string& owner) {
  std::lock_guard lock(mutex_);
  Statement q(db_, "SELECT COUNT(*) FROM runs WHERE owner = ? AND (state = ? OR state = ?)");
  q.bind(1, owner).bind(2, v1::QUEUED).bind(3, v1::RUNNING);
  q.step();
  return static_cast<long>(q.integer(0));
}

std::vector<std::string> Store::finished_before(long long unix_ms) {
  std::lock_guard lock(mutex_);
  Statement q(db_, "SELECT record FROM runs WHERE state = ? OR state = ? OR state = ?");
  q.bind(1, v1::SUCCEEDED).bind(2, v1::FAILED).bind(3, v1::CANCELLED);
  std::vector<std::string> ids;
  while (q.step()) {
    const auto run = parse_run(q.blob(0));
    if (run.finished_unix_ms() < unix_ms) ids.push_back(run.id());
  }
  return ids;
}

long Store::count_runs(v1::RunState state) {
  std::lock_guard lock(mutex_);
  Statement q(db_, "SELECT COUNT(*) FROM runs WHERE state = ?");
  q.bind(1, state);
  q.step();
  return static_cast<long>(q.integer(0));
}

}  // namespace debris::server
