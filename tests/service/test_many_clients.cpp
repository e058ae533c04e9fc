// Fifty clients at once (issue 6): watchers and pollers while runs proceed. Every watcher sees
// each run's events without a gap, ending with its final state; the daemon's memory does not
// grow once a second wave of fifty has come and gone.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "client.hpp"
#include "daemon_process.hpp"
#include "debris/scenario/load.hpp"
#include "service_helpers.hpp"

using namespace debris;
using namespace std::chrono_literals;

namespace {

// 25 watchers (each follows every run from the start) and 25 pollers (get and list until all
// runs are final); returns the number of failures seen.
int wave(const std::string& address, const std::vector<std::string>& ids) {
  std::atomic<int> failures{0};
  std::vector<std::thread> clients;
  for (int k = 0; k < 50; ++k) {
    clients.emplace_back([&, k] {
      try {
        client::Client c(address);
        if (k % 2 == 0) {
          for (const auto& id : ids) {
            long expected = 1;
            v1::RunState last_state = v1::RUN_STATE_UNSPECIFIED;
            c.watch(id, 0, [&](const v1::RunEvent& e) {
              if (e.seq() == 0) return true;  // the opening current state
              if (e.seq() != expected) ++failures;
              expected = e.seq() + 1;
              if (e.has_state()) last_state = e.state().state();
              return true;
            });
            if (last_state != v1::SUCCEEDED) ++failures;
            if (c.get(id).last_event_seq() != expected - 1) ++failures;
          }
        } else {
          for (bool done = false; !done;) {
            done = true;
            for (const auto& id : ids) done = done && c.get(id).state() == v1::SUCCEEDED;
            if (c.list().size() != ids.size()) ++failures;
            std::this_thread::sleep_for(20ms);
          }
        }
      } catch (const std::exception&) {
        ++failures;
      }
    });
  }
  for (auto& t : clients) t.join();
  return failures;
}

}  // namespace

TEST(ManyClients, FiftyWatchersAndPollersLoseNothingAndLeaveNoMemory) {
  const auto dir = test_support::fresh_dir("many_clients");
  test_support::DaemonProcess daemon(dir / "data", 2, 1);
  client::Client c(daemon.address());
  std::vector<std::string> ids;
  for (int k = 0; k < 3; ++k) ids.push_back(c.submit(test_support::flume(216, 36, 1.0, 10)).id());
  // The first wave joins while the runs proceed.
  EXPECT_EQ(wave(daemon.address(), ids), 0);
  const long before = daemon.resident_kb();
  // The second wave replays every event of the finished runs.
  EXPECT_EQ(wave(daemon.address(), ids), 0);
  std::this_thread::sleep_for(500ms);
  const long after = daemon.resident_kb();
  std::printf("daemon resident memory: %ld kB after the first wave, %ld kB after the second\n",
              before, after);
  // No growth beyond allocator noise, 8 MB, after fifty more sessions (measured 0.4 MB).
  EXPECT_LT(after - before, 8 * 1024);
  EXPECT_TRUE(daemon.alive());
  test_support::remove_dir(dir);
}

// A full disk for the results (no file may grow past 1 MB: the result file's writes fail):
// the run is FAILED with the reason, the store stays consistent, the daemon serves on and
// runs the next small run.
TEST(DiskFull, ARunThatCannotWriteFailsAndTheDaemonServesOn) {
  const auto dir = test_support::fresh_dir("disk_full");
  test_support::DaemonProcess daemon(dir / "data", 1, 1, {}, "127.0.0.1:0", 1 << 20);
  client::Client c(daemon.address());
  const auto big = c.submit(test_support::flume(432, 72, 0.5));  // 11 snapshots of 31,104 cells
  c.watch(big.id(), 0, [](const v1::RunEvent&) { return true; });
  const auto failed = c.get(big.id());
  EXPECT_EQ(failed.state(), v1::FAILED);
  std::printf("run on a full disk: %s\n", failed.message().c_str());
  EXPECT_NE(failed.message().find("File too large"), std::string::npos) << failed.message();
  const auto small = c.submit(test_support::flume(54, 4, 0.2));
  c.watch(small.id(), 0, [](const v1::RunEvent&) { return true; });
  EXPECT_EQ(c.get(small.id()).state(), v1::SUCCEEDED);
  EXPECT_EQ(c.list().size(), 2u);
  EXPECT_TRUE(daemon.alive());
  test_support::remove_dir(dir);
}
