// The operator's limits end to end (server/limits.hpp): checked at submit with
// RESOURCE_EXHAUSTED naming the limit and the value, the per-user cap on queued and running
// runs, the wall-time limit (FAILED, results kept), the removal of old finished runs, and the
// request size.
#include <gtest/gtest.h>

#include <thread>

#include "client.hpp"
#include "daemon_process.hpp"
#include "debris/io/result_file.hpp"
#include "debris/scenario/load.hpp"
#include "service_helpers.hpp"

using namespace debris;
using namespace std::chrono_literals;

namespace {

// The status and message of a call that should fail.
std::pair<grpc::StatusCode, std::string> failure(const std::function<void()>& call) {
  try {
    call();
  } catch (const client::ClientError& e) {
    return {e.code(), e.what()};
  }
  return {grpc::StatusCode::OK, ""};
}

using test_support::wait_final;

}  // namespace

TEST(Limits, SubmitChecksSizeTimeOutputAndRunsPerUser) {
  const auto dir = test_support::fresh_dir("limits_submit");
  test_support::DaemonProcess daemon(dir / "data", 1, 1,
                                     {"--max-points", "20000", "--max-sim-time", "2",
                                      "--max-output-bytes", "1e7", "--max-runs-per-user", "1"});
  client::Client c(daemon.address());
  auto [code, message] = failure([&] { c.submit(test_support::flume(432, 72, 1)); });
  EXPECT_EQ(code, grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(message, "limit --max-points 2e+04: the scenario has about 3.11e+04 cells or nodes");
  std::tie(code, message) = failure([&] { c.submit(test_support::flume(108, 6, 3)); });
  EXPECT_EQ(code, grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(message, "limit --max-sim-time 2 s: end_time is 3 s");
  auto many = test_support::flume(216, 36, 1);
  many.set_output_interval(0.001);  // 1001 snapshots of 7776 cells
  std::tie(code, message) = failure([&] { c.submit(many); });
  EXPECT_EQ(code, grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(message.find("--max-output-bytes 1e+07: 1001 snapshots"), std::string::npos) << message;
  EXPECT_TRUE(c.list().empty());  // nothing queued
  // One queued or running run at a time.
  const auto first = c.submit(test_support::flume(216, 36, 1.5));
  std::tie(code, message) = failure([&] { c.submit(test_support::flume(108, 6, 0.3)); });
  EXPECT_EQ(code, grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(message, "limit --max-runs-per-user 1: you have 1 queued or running");
  c.cancel(first.id());
  wait_final(c, first.id());
  const auto second = c.submit(test_support::flume(108, 6, 0.3));
  EXPECT_EQ(wait_final(c, second.id()).state(), v1::SUCCEEDED);
  EXPECT_TRUE(daemon.alive());
  test_support::remove_dir(dir);
}

TEST(Limits, WallTimeStopsARunAndKeepsItsResults) {
  const auto dir = test_support::fresh_dir("limits_wall");
  test_support::DaemonProcess daemon(dir / "data", 1, 1, {"--max-wall-time", "1"});
  client::Client c(daemon.address());
  const auto run = c.submit(test_support::flume(432, 72, 1.5));  // several seconds on one thread
  const auto done = wait_final(c, run.id());
  EXPECT_EQ(done.state(), v1::FAILED);
  EXPECT_NE(done.message().find("wall-time limit of 1"), std::string::npos) << done.message();
  EXPECT_NE(done.message().find("results so far kept"), std::string::npos);
  EXPECT_GE(io::list_snapshots(std::filesystem::path(done.result_dir()) / "result.h5").size(), 1u);
  // A short run is not touched.
  const auto quick = c.submit(test_support::flume(108, 6, 0.3));
  EXPECT_EQ(wait_final(c, quick.id()).state(), v1::SUCCEEDED);
  test_support::remove_dir(dir);
}

TEST(Limits, OldFinishedRunsAreRemovedAndLargeRequestsRefused) {
  const auto dir = test_support::fresh_dir("limits_age");
  test_support::DaemonProcess daemon(
      dir / "data", 1, 1, {"--delete-finished-after", "1", "--max-request-bytes", "65536"});
  client::Client c(daemon.address());
  const auto run = c.submit(test_support::flume(108, 6, 0.3));
  const auto done = wait_final(c, run.id());
  EXPECT_EQ(done.state(), v1::SUCCEEDED);
  const auto folder = std::filesystem::path(done.result_dir());
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (std::filesystem::exists(folder) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(100ms);
  EXPECT_FALSE(std::filesystem::exists(folder));
  EXPECT_EQ(failure([&] { c.get(run.id()); }).first, grpc::StatusCode::NOT_FOUND);
  // A request over --max-request-bytes: refused by gRPC, the daemon serves on.
  auto big = test_support::flume(108, 6, 0.3);
  big.set_name(std::string(100000, 'x'));
  EXPECT_EQ(failure([&] { c.submit(big); }).first, grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_TRUE(c.list().empty());
  EXPECT_TRUE(daemon.alive());
  test_support::remove_dir(dir);
}
