#include "metrics.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstring>
#include <sstream>
#include <stdexcept>

namespace debris::server {

void RunMetrics::run_finished(double wall_seconds) {
  std::lock_guard lock(mutex_);
  duration_sum_ += wall_seconds;
  ++duration_count_;
}

std::pair<double, long> RunMetrics::durations() {
  std::lock_guard lock(mutex_);
  return {duration_sum_, duration_count_};
}

std::string prometheus_text(Store& store, RunMetrics& metrics) {
  std::ostringstream out;
  out << "# HELP debris_queue_length Runs waiting to start.\n"
      << "# TYPE debris_queue_length gauge\n"
      << "debris_queue_length " << store.count_runs(v1::QUEUED) << "\n"
      << "# HELP debris_runs Runs in the store by state.\n"
      << "# TYPE debris_runs gauge\n";
  for (const auto state : {v1::QUEUED, v1::RUNNING, v1::SUCCEEDED, v1::FAILED, v1::CANCELLED})
    out << "debris_runs{state=\"" << v1::RunState_Name(state) << "\"} " << store.count_runs(state)
        << "\n";
  const auto [sum, count] = metrics.durations();
  out << "# HELP debris_run_duration_seconds Wall time of the runs finished since the daemon "
         "started.\n"
      << "# TYPE debris_run_duration_seconds summary\n"
      << "debris_run_duration_seconds_sum " << sum << "\n"
      << "debris_run_duration_seconds_count " << count << "\n"
      << "# HELP debris_run_steps_per_second Steps per second of each running run, so far.\n"
      << "# TYPE debris_run_steps_per_second gauge\n";
  long cursor = 0;
  for (const auto& run : store.list_runs(v1::RUNNING, 0, 10000, &cursor)) {
    const auto& p = run.progress();
    out << "debris_run_steps_per_second{run=\"" << run.id() << "\"} "
        << (p.wall_seconds() > 0 ? static_cast<double>(p.step()) / p.wall_seconds() : 0.0) << "\n";
  }
  out << "# HELP debris_bytes_written_total Bytes of results written since the daemon started.\n"
      << "# TYPE debris_bytes_written_total counter\n"
      << "debris_bytes_written_total " << metrics.bytes_written() << "\n";
  return out.str();
}

MetricsServer::MetricsServer(const std::string& listen, std::function<std::string()> body)
    : body_(std::move(body)) {
  const auto colon = listen.rfind(':');
  std::string host = listen.substr(0, colon);
  if (host == "localhost") host = "127.0.0.1";
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  int port = -1;
  try {
    port = colon == std::string::npos ? -1 : std::stoi(listen.substr(colon + 1));
  } catch (const std::exception&) {
  }
  if (port < 0 || port > 65535 || inet_pton(AF_INET, host.c_str(), &addr.sin_addr) != 1)
    throw std::runtime_error("--metrics-listen " + listen + ": expected IPV4:PORT");
  addr.sin_port = htons(static_cast<uint16_t>(port));
  socket_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  const int yes = 1;
  setsockopt(socket_, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  if (socket_ < 0 || bind(socket_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
      ::listen(socket_, 16) != 0) {
    const std::string why = std::strerror(errno);
    if (socket_ >= 0) close(socket_);
    throw std::runtime_error("--metrics-listen " + listen + ": " + why);
  }
  socklen_t length = sizeof addr;
  getsockname(socket_, reinterpret_cast<sockaddr*>(&addr), &length);
  address_ = host + ":" + std::to_string(ntohs(addr.sin_port));
  thread_ = std::jthread([this](std::stop_token stop) { serve(stop); });
}

MetricsServer::~MetricsServer() {
  thread_.request_stop();
  if (thread_.joinable()) thread_.join();
  close(socket_);
}

void MetricsServer::serve(std::stop_token stop) {
  while (!stop.stop_requested()) {
    pollfd p{socket_, POLLIN, 0};
    if (poll(&p, 1, 200) <= 0) continue;
    const int client = accept4(socket_, nullptr, nullptr, SOCK_CLOEXEC);
    if (client < 0) continue;
    answer(client);
    close(client);
  }
}

void MetricsServer::answer(int client) {
  timeval timeout{2, 0};
  setsockopt(client, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  setsockopt(client, SOL_SOCKET, SO_SNDTIMEO, &timeout, sizeof timeout);
  std::string request;
  char buffer[1024];
  while (request.find("\r\n\r\n") == std::string::npos && request.size() < 8192) {
    const ssize_t n = recv(client, buffer, sizeof buffer, 0);
    if (n <= 0) break;
    request.append(buffer, static_cast<std::size_t>(n));
  }
  const bool metrics = request.starts_with("GET /metrics ") || request.starts_with("GET /metrics?");
  std::string body, status = "404 Not Found", type = "text/plain";
  if (metrics) {
    try {
      body = body_();
      status = "200 OK";
      type = "text/plain; version=0.0.4";
    } catch (const std::exception& e) {
      status = "500 Internal Server Error";
      body = std::string(e.what()) + "\n";
    }
  } else {
    body = "only GET /metrics is served here\n";
  }
  const std::string response = "HTTP/1.1 " + status + "\r\nContent-Type: " + type +
                               "\r\nContent-Length: " + std::to_string(body.size()) +
                               "\r\nConnection: close\r\n\r\n" + body;
  std::size_t sent = 0;
  while (sent < response.size()) {
    const ssize_t n = send(client, response.data() + sent, response.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) break;
    sent += static_cast<std::size_t>(n);
  }
}

}  // namespace debris::server
