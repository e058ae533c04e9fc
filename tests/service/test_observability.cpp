// What an operator watches: the Prometheus endpoint (server/metrics.hpp), JSON log lines with
// the run id (server/logging.hpp) and the version.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <thread>

#include "client.hpp"
#include "daemon_process.hpp"
#include "debris/scenario/load.hpp"
#include "service_helpers.hpp"

using namespace debris;
using namespace std::chrono_literals;

namespace {

// GET `path` from host:port over a plain socket; the whole response.
std::string http_get(const std::string& address, const std::string& path) {
  const auto colon = address.rfind(':');
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(std::stoi(address.substr(colon + 1))));
  inet_pton(AF_INET, address.substr(0, colon).c_str(), &addr.sin_addr);
  const int s = socket(AF_INET, SOCK_STREAM, 0);
  if (connect(s, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    close(s);
    return "";
  }
  const std::string request = "GET " + path + " HTTP/1.1\r\nHost: x\r\n\r\n";
  send(s, request.data(), request.size(), 0);
  std::string response;
  char buffer[4096];
  for (ssize_t n; (n = recv(s, buffer, sizeof buffer, 0)) > 0;) response.append(buffer, n);
  close(s);
  return response;
}

// The value of a metric line `name value`, or -1.
double metric(const std::string& text, const std::string& name) {
  const auto at = text.find("\n" + name + " ");
  return at == std::string::npos ? -1 : std::stod(text.substr(at + name.size() + 2));
}

}  // namespace

TEST(Observability, MetricsJsonLogsAndVersion) {
  const auto dir = test_support::fresh_dir("observability");
  test_support::DaemonProcess daemon(dir / "data", 1, 1,
                                     {"--metrics-listen", "127.0.0.1:0", "--log-format", "json"});
  const auto address = test_support::read_text(dir / "data" / "debrisd.metrics.address");
  ASSERT_FALSE(address.empty());
  const std::string where = address.substr(0, address.find('\n'));
  client::Client c(daemon.address());

  // A running run shows its steps per second.
  const auto slow = c.submit(test_support::flume(432, 72, 1.5));
  c.watch(slow.id(), 0, [](const v1::RunEvent& e) { return !e.has_progress(); });
  std::this_thread::sleep_for(300ms);
  auto text = http_get(where, "/metrics");
  EXPECT_EQ(text.rfind("HTTP/1.1 200 OK\r\n", 0), 0u) << text;
  EXPECT_NE(text.find("Content-Type: text/plain; version=0.0.4"), std::string::npos);
  EXPECT_NE(text.find("debris_run_steps_per_second{run=\"" + slow.id() + "\"} "), std::string::npos)
      << text;
  EXPECT_EQ(metric(text, "debris_runs{state=\"RUNNING\"}"), 1);
  c.cancel(slow.id());
  c.watch(slow.id(), 0, [](const v1::RunEvent&) { return true; });

  const auto quick = c.submit(test_support::flume(108, 6, 0.3));
  c.watch(quick.id(), 0, [](const v1::RunEvent&) { return true; });
  text = http_get(where, "/metrics");
  EXPECT_EQ(metric(text, "debris_queue_length"), 0);
  EXPECT_EQ(metric(text, "debris_runs{state=\"SUCCEEDED\"}"), 1);
  EXPECT_EQ(metric(text, "debris_runs{state=\"CANCELLED\"}"), 1);
  EXPECT_EQ(metric(text, "debris_run_duration_seconds_count"), 2);
  EXPECT_GT(metric(text, "debris_run_duration_seconds_sum"), 0);
  EXPECT_GT(metric(text, "debris_bytes_written_total"), 1000) << text;
  EXPECT_EQ(text.find("debris_run_steps_per_second{"), std::string::npos);
  EXPECT_EQ(http_get(where, "/other").rfind("HTTP/1.1 404", 0), 0u);

  // JSON log lines: one object per line; the lines about a run carry its id.
  const int status = daemon.terminate();
  EXPECT_EQ(status, 0);
  std::istringstream log(test_support::read_text(dir / "data" / "debrisd.log"));
  int lines = 0, about_quick = 0;
  for (std::string line; std::getline(log, line);) {
    if (line.empty() || line[0] != '{') continue;  // gRPC's own stderr lines, if any
    ++lines;
    EXPECT_EQ(line.back(), '}') << line;
    EXPECT_EQ(line.rfind("{\"time\":\"", 0), 0u) << line;
    EXPECT_NE(line.find("\"level\":\""), std::string::npos) << line;
    if (line.find("\"message\":\"run " + quick.id()) != std::string::npos) {
      EXPECT_NE(line.find("\"run\":\"" + quick.id() + "\""), std::string::npos) << line;
      ++about_quick;
    }
  }
  EXPECT_GT(lines, 5);
  EXPECT_GT(about_quick, 2);

  // --version.
  const auto out = dir / "version.txt";
  ASSERT_EQ(std::system((std::string(DEBRISD_PATH) + " --version > " + out.string()).c_str()), 0);
  EXPECT_EQ(test_support::read_text(out), std::string("debrisd ") + DEBRIS_VERSION + "\n");
  test_support::remove_dir(dir);
}
