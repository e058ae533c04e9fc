// The standard gRPC health service answers SERVING, so generic probes work (Client::serving
// asks grpc.health.v1.Health/Check with a generic stub, as a probe does).
#include <gtest/gtest.h>

#include "client.hpp"
#include "daemon_process.hpp"

TEST(Service, HealthServiceAnswersServing) {
  const auto dir = debris::test_support::fresh_dir("health");
  debris::test_support::DaemonProcess daemon(dir);
  debris::client::Client c(daemon.address());
  EXPECT_TRUE(c.serving());
  debris::test_support::remove_dir(dir);
}
