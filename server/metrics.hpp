#pragma once
// The daemon's metrics in the Prometheus text format (version 0.0.4), served over plain HTTP on
// a port of their own (--metrics-listen): queue length, runs by state, durations of finished
// runs, steps per second of running runs, bytes written. Keep that port private: it names the
// running runs.
#include <atomic>
#include <functional>
#include <mutex>
#include <stop_token>
#include <string>
#include <thread>

#include "store.hpp"

namespace debris::server {

// What the run manager counts as runs proceed (thread-safe).
class RunMetrics {
 public:
  void add_bytes_written(long long bytes) { bytes_written_ += bytes; }
  void run_finished(double wall_seconds);
  long long bytes_written() const { return bytes_written_; }
  // Sum and count of the wall durations of the runs finished since the daemon started.
  std::pair<double, long> durations();

 private:
  std::atomic<long long> bytes_written_{0};
  std::mutex mutex_;
  double duration_sum_ = 0;
  long duration_count_ = 0;
};

// The exposition of the store's runs and the counters.
std::string prometheus_text(Store& store, RunMetrics& metrics);

// A minimal HTTP/1.1 server on its own thread: GET /metrics answers `body()` as
// text/plain; version=0.0.4, anything else 404. One connection at a time, 2 s to send the
// request. Throws std::runtime_error if it cannot listen.
class MetricsServer {
 public:
  // listen: "host:port" with an IPv4 host or localhost; port 0 picks a free one.
  MetricsServer(const std::string& listen, std::function<std::string()> body);
  ~MetricsServer();
  MetricsServer(const MetricsServer&) = delete;
  MetricsServer& operator=(const MetricsServer&) = delete;
  // host:port as bound.
  const std::string& address() const { return address_; }

 private:
  void serve(std::stop_token stop);
  void answer(int client);

  int socket_ = -1;
  std::string address_;
  std::function<std::string()> body_;
  std::jthread thread_;
};

}  // namespace debris::server
