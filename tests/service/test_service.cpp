// The service end to end: a real debrisd, the client library the CLI uses, loopback.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <fstream>
#include <sstream>
#include <thread>

#include "client.hpp"
#include "daemon_process.hpp"
#include "debris/io/result_file.hpp"
#include "debris/runtime/run_loop.hpp"
#include "debris/scenario/load.hpp"
#include "service_helpers.hpp"

using namespace debris;
using namespace std::chrono_literals;

namespace {

v1::Scenario small() { return test_support::flume(108, 6, 0.5); }
// Several seconds of work on one thread.
v1::Scenario slow() { return test_support::flume(432, 72, 1.5); }

using test_support::wait_final;

// Blocks until the run reports progress beyond step 0.
void wait_running(client::Client& c, const std::string& id) {
  c.watch(id, 0,
          [](const v1::RunEvent& e) { return !(e.has_progress() && e.progress().step() > 0); });
}

}  // namespace

TEST(Service, SubmitWatchFetchMatchesLocalRun) {
  const auto dir = test_support::fresh_dir("service_submit");
  test_support::DaemonProcess daemon(dir / "data");
  client::Client c(daemon.address());
  const auto scenario = small();
  const auto run = c.submit(scenario);
  EXPECT_EQ(run.state(), v1::QUEUED);

  std::vector<v1::RunEvent> events;
  c.watch(run.id(), 0, [&](const v1::RunEvent& e) {
    events.push_back(e);
    return true;
  });
  ASSERT_FALSE(events.empty());
  EXPECT_TRUE(events.front().has_current());
  double last_time = -1;
  long last_step = -1, last_seq = 0;
  int snapshots = 0;
  for (const auto& e : events) {
    if (e.seq() > 0) {
      EXPECT_EQ(e.seq(), last_seq + 1) << "events are numbered without gaps";
      last_seq = e.seq();
    }
    if (e.has_progress()) {
      EXPECT_GE(e.progress().sim_time(), last_time) << "progress went backwards";
      EXPECT_GE(e.progress().step(), last_step);
      last_time = e.progress().sim_time();
      last_step = e.progress().step();
    }
    snapshots += e.has_snapshot();
  }
  EXPECT_DOUBLE_EQ(last_time, scenario.end_time());
  EXPECT_EQ(snapshots, 6);  // t = 0 and five outputs
  ASSERT_TRUE(events.back().has_state());
  EXPECT_EQ(events.back().state().state(), v1::SUCCEEDED) << events.back().state().message();

  // The daemon's last snapshot equals a local-mode run of the same scenario, value for value.
  const auto remote = c.read_snapshot(run.id(), -1, {}, 1000);  // small chunks: reassembly
  omp_set_num_threads(1);
  runtime::RunObserver quiet;
  std::stop_source never;
  runtime::run_scenario(scenario, dir / "local", "local", quiet, never.get_token());
  ASSERT_EQ(remote.index, 5);
  ASSERT_EQ(remote.shape, (std::vector<long>{6, 108}));
  for (const auto& field : remote.fields) {
    std::vector<long> shape;
    const auto local = io::read_field(dir / "local/result.h5", 5, field.name, shape);
    EXPECT_EQ(local.values, field.values) << field.name;
  }
  EXPECT_FALSE(remote.fields.empty());

  const auto file = dir / "fetched.h5";
  EXPECT_GT(c.download_result(run.id(), file), 0);
  EXPECT_EQ(io::list_snapshots(file).size(), 6u);
  EXPECT_TRUE(std::filesystem::exists(run.result_dir() + "/result.xdmf"));
  EXPECT_TRUE(std::filesystem::exists(run.result_dir() + "/scenario.json"));
  EXPECT_TRUE(std::filesystem::exists(run.result_dir() + "/run.log"));
  test_support::remove_dir(dir);
}

TEST(Service, InvalidScenarioIsRejectedAndNothingQueued) {
  const auto dir = test_support::fresh_dir("service_invalid");
  test_support::DaemonProcess daemon(dir / "data");
  client::Client c(daemon.address());
  auto bad = small();
  bad.mutable_shallow()->mutable_material()->set_bed_friction_deg(95);
  try {
    c.submit(bad);
    FAIL() << "accepted an invalid scenario";
  } catch (const client::ClientError& e) {
    EXPECT_EQ(e.code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(std::string(e.what()).find("shallow.material.bed_friction_deg"), std::string::npos)
        << e.what();
  }
  EXPECT_TRUE(c.list().empty());
  const auto report = c.validate(bad);
  EXPECT_FALSE(report.valid());
  ASSERT_GT(report.errors_size(), 0);
  EXPECT_EQ(report.errors(0).field(), "shallow.material.bed_friction_deg");
  EXPECT_TRUE(c.validate(small()).valid());
  EXPECT_TRUE(c.list().empty());
  test_support::remove_dir(dir);
}

TEST(Service, CancelRunningRunKeepsPartialResults) {
  const auto dir = test_support::fresh_dir("service_cancel");
  test_support::DaemonProcess daemon(dir / "data");
  client::Client c(daemon.address());
  const auto run = c.submit(slow());
  wait_running(c, run.id());
  const auto asked = std::chrono::steady_clock::now();
  c.cancel(run.id());
  const auto final = wait_final(c, run.id());
  EXPECT_EQ(final.state(), v1::CANCELLED) << final.message();
  EXPECT_LT(std::chrono::steady_clock::now() - asked, 5s) << "cancel took too long";
  EXPECT_LT(final.progress().sim_time(), 1.5);
  const auto partial = c.read_snapshot(run.id(), -1, {"depth"});
  ASSERT_EQ(partial.fields.size(), 1u);
  EXPECT_GE(partial.index, 1) << "the state at cancellation is kept as a snapshot";
  EXPECT_EQ(test_support::code_of([&] { c.cancel(run.id()); }),
            grpc::StatusCode::FAILED_PRECONDITION);
  test_support::remove_dir(dir);
}

TEST(Service, QueuedRunsSurviveARestart) {
  const auto dir = test_support::fresh_dir("service_restart");
  auto daemon = std::make_unique<test_support::DaemonProcess>(dir / "data");
  std::vector<std::string> ids;
  {
    client::Client c(daemon->address());
    ids.push_back(c.submit(slow()).id());
    ids.push_back(c.submit(small()).id());
    ids.push_back(c.submit(small()).id());
    wait_running(c, ids[0]);
    EXPECT_EQ(c.get(ids[1]).state(), v1::QUEUED);
  }
  EXPECT_EQ(daemon->terminate(), 0) << "SIGTERM stops the daemon cleanly";
  daemon = std::make_unique<test_support::DaemonProcess>(dir / "data");
  client::Client c(daemon->address());
  EXPECT_EQ(c.list().size(), 3u);
  for (const auto& id : ids) {
    const auto run = wait_final(c, id);
    EXPECT_EQ(run.state(), v1::SUCCEEDED) << id << ": " << run.message();
  }
  // Submission order is kept: the first run was interrupted and started again.
  EXPECT_EQ(c.get(ids[0]).attempts(), 2);
  test_support::remove_dir(dir);
}

TEST(Service, KilledDaemonRerunsTheInterruptedRun) {
  const auto dir = test_support::fresh_dir("service_kill9");
  auto daemon = std::make_unique<test_support::DaemonProcess>(dir / "data");
  std::string id;
  long seq_before = 0;
  {
    client::Client c(daemon->address());
    id = c.submit(test_support::flume(216, 36, 1.5)).id();
    wait_running(c, id);
    seq_before = c.get(id).last_event_seq();
  }
  daemon->kill_hard();
  daemon = std::make_unique<test_support::DaemonProcess>(dir / "data");
  client::Client c(daemon->address());
  const auto run = wait_final(c, id);
  EXPECT_EQ(run.state(), v1::SUCCEEDED) << run.message();
  EXPECT_EQ(run.attempts(), 2);
  EXPECT_GT(run.last_event_seq(), seq_before) << "events continue after the restart";
  // The event log tells what happened: re-queued with a reason.
  bool requeued = false;
  c.watch(id, seq_before, [&](const v1::RunEvent& e) {
    if (e.has_state() && e.state().state() == v1::QUEUED)
      requeued = e.state().message().find("queued again") != std::string::npos;
    return true;
  });
  EXPECT_TRUE(requeued);
  EXPECT_EQ(io::list_snapshots(run.result_dir() + "/result.h5").size(), 6u);
  test_support::remove_dir(dir);
}

TEST(Service, TwoWatchersSeeTheSameEventsAndADisconnectDisturbsNothing) {
  const auto dir = test_support::fresh_dir("service_watchers");
  test_support::DaemonProcess daemon(dir / "data");
  client::Client c(daemon.address());
  const auto run = c.submit(test_support::flume(216, 36, 1.0));
  std::vector<std::string> a, b;
  auto collect = [&](std::vector<std::string>& out) {
    client::Client own(daemon.address());
    own.watch(run.id(), 0, [&](const v1::RunEvent& e) {
      if (e.seq() > 0) out.push_back(e.SerializeAsString());
      return true;
    });
  };
  std::thread first(collect, std::ref(a)), second(collect, std::ref(b));
  // A third watcher hangs up after three events.
  int seen = 0;
  client::Client(daemon.address()).watch(run.id(), 0, [&](const v1::RunEvent&) {
    return ++seen < 3;
  });
  first.join();
  second.join();
  EXPECT_EQ(seen, 3);
  EXPECT_EQ(a, b);
  EXPECT_GT(a.size(), 8u);
  EXPECT_EQ(c.get(run.id()).state(), v1::SUCCEEDED);
  // Resuming from a sequence number yields exactly the rest, after the current state.
  std::vector<std::string> rest;
  bool opened_with_current = false;
  c.watch(run.id(), 4, [&](const v1::RunEvent& e) {
    if (e.seq() == 0)
      opened_with_current = e.has_current();
    else
      rest.push_back(e.SerializeAsString());
    return true;
  });
  EXPECT_TRUE(opened_with_current);
  EXPECT_EQ(rest, std::vector<std::string>(a.begin() + 4, a.end()));
  test_support::remove_dir(dir);
}

TEST(Service, ErrorsListingAndDeletion) {
  const auto dir = test_support::fresh_dir("service_errors");
  test_support::DaemonProcess daemon(dir / "data", 1, 1);
  client::Client c(daemon.address());
  EXPECT_EQ(test_support::code_of([&] { c.get("nope"); }), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(test_support::code_of([&] { c.cancel("nope"); }), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(test_support::code_of([&] { c.read_snapshot("nope", 0, {}); }),
            grpc::StatusCode::NOT_FOUND);
  const auto first = c.submit(slow());
  const auto queued = c.submit(small());
  EXPECT_EQ(test_support::code_of([&] { c.remove(first.id()); }),
            grpc::StatusCode::FAILED_PRECONDITION);
  // A queued run is cancelled at once.
  EXPECT_EQ(c.cancel(queued.id()).state(), v1::CANCELLED);
  c.cancel(first.id());
  EXPECT_EQ(wait_final(c, first.id()).state(), v1::CANCELLED);
  const auto done = c.submit(small());
  wait_final(c, done.id());
  EXPECT_EQ(test_support::code_of([&] { c.read_snapshot(done.id(), 99, {}); }),
            grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(test_support::code_of([&] { c.read_snapshot(done.id(), 0, {"no_such_field"}); }),
            grpc::StatusCode::NOT_FOUND);
  // Paging and filtering.
  EXPECT_EQ(c.list(v1::RUN_STATE_UNSPECIFIED, 1).size(), 3u);
  EXPECT_EQ(c.list(v1::CANCELLED).size(), 2u);
  EXPECT_EQ(c.list(v1::SUCCEEDED).size(), 1u);
  c.remove(done.id());
  EXPECT_EQ(test_support::code_of([&] { c.get(done.id()); }), grpc::StatusCode::NOT_FOUND);
  EXPECT_FALSE(std::filesystem::exists(done.result_dir()));
  EXPECT_TRUE(daemon.alive());
  test_support::remove_dir(dir);
}

TEST(Service, SpectralRunThroughTheDaemon) {
  const auto dir = test_support::fresh_dir("service_smpm");
  test_support::DaemonProcess daemon(dir / "data");
  client::Client c(daemon.address());
  auto s = test_support::example("flume_smpm.json", 0.05);
  auto* smpm = s.mutable_shallow()->mutable_numerics()->mutable_smpm();
  smpm->set_subdomains_x(27);
  smpm->set_subdomains_y(3);
  EXPECT_NE(c.validate(s).summary().find("smpm"), std::string::npos);
  const auto run = c.submit(s);
  const auto final = wait_final(c, run.id());
  ASSERT_EQ(final.state(), v1::SUCCEEDED) << final.message();
  // Nodal fields come as (subdomains, N + 1, N + 1).
  const auto snapshot = c.read_snapshot(run.id(), -1, {"depth"});
  EXPECT_EQ(snapshot.shape, (std::vector<long>{81, 9, 9}));
  ASSERT_EQ(snapshot.fields.size(), 1u);
  EXPECT_EQ(snapshot.fields[0].values.size(), 81u * 81u);
  std::ifstream xdmf(final.result_dir() + "/result.xdmf");
  std::stringstream text;
  text << xdmf.rdbuf();
  EXPECT_NE(text.str().find("Center=\"Node\""), std::string::npos);
  EXPECT_NE(text.str().find("NumberOfElements=\"5184\""), std::string::npos);  // 81 x 8 x 8
  test_support::remove_dir(dir);
}

// The particle model through the same daemon path: a small tank, particle fields {n} and
// {n, 3}, and the positions of each snapshot.
TEST(Service, ParticlesRunThroughTheDaemon) {
  const auto dir = test_support::fresh_dir("service_particles");
  test_support::DaemonProcess daemon(dir / "data");
  client::Client c(daemon.address());
  // 10 x 4 x 10 dx of water in a 20 x 4 x 20 dx tank open at the top.
  const auto s = scenario::parse_scenario(R"({
    "name": "tank", "end_time": 0.01, "output_interval": 0.005,
    "particles": {
      "spacing": 0.01,
      "domain": { "lower": { "x": 0, "y": 0, "z": 0 }, "upper": { "x": 0.2, "y": 0.04, "z": 0.2 } },
      "fluid_blocks": [ { "box": { "lower": { "x": 0, "y": 0, "z": 0 },
                                   "upper": { "x": 0.1, "y": 0.04, "z": 0.1 } },
                          "hydrostatic": true } ],
      "walls": [ { "box": { "box": { "lower": { "x": 0, "y": 0, "z": 0 },
                                     "upper": { "x": 0.2, "y": 0.04, "z": 0.2 } },
                            "open_faces": ["FACE_Z_MAX"] } } ] } })");
  EXPECT_NE(c.validate(s).summary().find("particles/sph ~400 fluid particles"), std::string::npos)
      << c.validate(s).summary();
  const auto run = c.submit(s);
  const auto final = wait_final(c, run.id());
  ASSERT_EQ(final.state(), v1::SUCCEEDED) << final.message();
  const auto snapshot = c.read_snapshot(run.id(), -1, {"velocity", "density"});
  ASSERT_EQ(snapshot.fields.size(), 2u);
  ASSERT_EQ(snapshot.shapes.size(), 2u);
  EXPECT_EQ(snapshot.shapes[0], (std::vector<long>{400, 3}));
  EXPECT_EQ(snapshot.shapes[1], (std::vector<long>{400}));
  const auto file = std::filesystem::path(final.result_dir()) / "result.h5";
  const auto snapshots = io::list_snapshots(file);
  ASSERT_EQ(snapshots.size(), 3u);
  std::vector<long> shape;
  const auto points = io::read_field(file, snapshots.back().index, "points", shape);
  EXPECT_EQ(shape, (std::vector<long>{400, 3}));
  for (double v : points.values) EXPECT_TRUE(std::isfinite(v));
  test_support::remove_dir(dir);
}

// The boulders of a snapshot come through ReadSnapshot as fields "boulders/<name>", and
// `debris fetch --snapshot` writes them (issue 5).
TEST(Service, BouldersThroughReadSnapshotAndFetch) {
  const auto dir = test_support::fresh_dir("service_boulders");
  test_support::DaemonProcess daemon(dir / "data");
  client::Client c(daemon.address());
  const auto run = c.submit(test_support::example("dam_break_boulders.json", 0.002));
  const auto final = wait_final(c, run.id());
  ASSERT_EQ(final.state(), v1::SUCCEEDED) << final.message();
  const auto all = c.read_snapshot(run.id(), -1, {});
  std::vector<std::string> names;
  for (const auto& f : all.fields) names.push_back(f.name);
  for (const char* name : {"boulders/points", "boulders/radius", "boulders/velocity",
                           "boulders/orientation", "boulders/sph_force"})
    EXPECT_NE(std::find(names.begin(), names.end(), name), names.end()) << name;
  const auto radius = c.read_snapshot(run.id(), -1, {"boulders/radius"});
  ASSERT_EQ(radius.fields.size(), 1u);
  const long boulders = radius.shapes[0][0];
  EXPECT_GT(boulders, 0);
  for (double r : radius.fields[0].values) EXPECT_GT(r, 0);
  // The CLI writes the snapshot, boulders included.
  const auto out = dir / "snap.h5";
  const std::string command = std::string(DEBRIS_CLI_PATH) + " --server " + daemon.address() +
                              " fetch " + run.id() + " --snapshot -1 -o " + out.string() + " > " +
                              (dir / "cli.out").string() + " 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0);
  const hid_t file = H5Fopen(out.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  const hid_t set = H5Dopen2(file, "boulders/radius", H5P_DEFAULT);
  ASSERT_GE(set, 0);
  const hid_t space = H5Dget_space(set);
  hsize_t dims[1] = {0};
  EXPECT_EQ(H5Sget_simple_extent_dims(space, dims, nullptr), 1);
  EXPECT_EQ(static_cast<long>(dims[0]), boulders);
  H5Sclose(space);
  H5Dclose(set);
  H5Fclose(file);
  test_support::remove_dir(dir);
}
