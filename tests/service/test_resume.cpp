// kill -9 of the daemon in the middle of a run, for each model: restarted, the daemon resumes
// the run from its newest checkpoint, and the result equals an uninterrupted run's bit for bit
// (the same thread count); the events go on with the next sequence numbers and every snapshot
// is announced once.
#include <gtest/gtest.h>
#include <omp.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <set>
#include <thread>

#include "../unit/result_compare.hpp"
#include "client.hpp"
#include "daemon_process.hpp"
#include "debris/runtime/run_loop.hpp"
#include "service_helpers.hpp"

using namespace debris;
namespace fs = std::filesystem;

namespace {

// True once the run's folder holds a whole checkpoint.
bool has_checkpoint(const fs::path& run_dir) {
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(run_dir / "checkpoints", ec))
    if (entry.is_directory() && entry.path().extension().empty()) return true;
  return false;
}

void kill_and_resume(v1::Scenario scenario, const std::string& name) {
  const auto dir = test_support::fresh_dir("resume_" + name);
  scenario.mutable_checkpoints()->set_interval(scenario.end_time() / 8);
  // The uninterrupted run, on one thread like the daemon's.
  omp_set_num_threads(1);
  runtime::RunObserver quiet;
  std::stop_source never;
  ASSERT_EQ(runtime::run_scenario(scenario, dir / "local", "local", quiet, never.get_token()),
            runtime::RunOutcome::completed);

  auto daemon = std::make_unique<test_support::DaemonProcess>(dir / "data");
  std::string id;
  fs::path run_dir;
  {
    client::Client c(daemon->address());
    const auto run = c.submit(scenario);
    id = run.id();
    run_dir = run.result_dir();
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (!has_checkpoint(run_dir) && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    ASSERT_TRUE(has_checkpoint(run_dir)) << "no checkpoint within 120 s";
    ASSERT_NE(c.get(id).state(), v1::SUCCEEDED) << "the run ended before the kill: make it longer";
  }
  daemon->kill_hard();
  daemon = std::make_unique<test_support::DaemonProcess>(dir / "data");
  client::Client c(daemon->address());
  const auto run = test_support::wait_final(c, id, std::chrono::seconds(300));
  ASSERT_EQ(run.state(), v1::SUCCEEDED) << run.message();
  EXPECT_EQ(run.attempts(), 2);
  test_support::expect_same_results(dir / "local/result.h5", run_dir / "result.h5");
  EXPECT_FALSE(fs::exists(run_dir / "checkpoints")) << "a finished run keeps no checkpoints";

  // The event log: numbered 1, 2, ... without a gap or a repeat across the kill; each snapshot
  // announced once, in order; the resumption told.
  long seq = 0;
  std::vector<int> snapshots;
  bool resumed = false;
  c.watch(id, 0, [&](const v1::RunEvent& e) {
    if (e.seq() > 0) {
      EXPECT_EQ(e.seq(), seq + 1);
      seq = e.seq();
    }
    if (e.has_snapshot()) snapshots.push_back(e.snapshot().index());
    if (e.has_log()) resumed |= e.log().text().rfind("resumed from the checkpoint", 0) == 0;
    return true;
  });
  EXPECT_EQ(seq, run.last_event_seq());
  std::vector<int> expected(io::list_snapshots(run_dir / "result.h5").size());
  for (std::size_t k = 0; k < expected.size(); ++k) expected[k] = static_cast<int>(k);
  EXPECT_EQ(snapshots, expected);
  EXPECT_TRUE(resumed);
  test_support::remove_dir(dir);
}

}  // namespace

TEST(Resume, FiniteVolumeRunResumesBitForBitAfterKill9) {
  kill_and_resume(test_support::flume(216, 36, 1.5, 6), "fv");
}

TEST(Resume, SpectralRunResumesBitForBitAfterKill9) {
  auto s = test_support::example("flume_smpm.json", 0.6);
  s.set_output_interval(0.1);
  auto* smpm = s.mutable_shallow()->mutable_numerics()->mutable_smpm();
  smpm->set_subdomains_x(36);
  smpm->set_subdomains_y(6);
  kill_and_resume(s, "smpm");
}

TEST(Resume, ParticleRunWithBouldersResumesBitForBitAfterKill9) {
  // Coarser than the example (dx = 1.5 cm; the boulders still span 4 dx), so that each of the
  // two runs takes some 15 s.
  auto s = test_support::example("dam_break_boulders.json", 0.08);
  s.set_output_interval(0.02);
  s.mutable_particles()->set_spacing(0.015);
  kill_and_resume(s, "sph_dem");
}

TEST(Resume, ResultsFetchedDuringARunAreAlwaysWholeFiles) {
  // A particle run with boulders: snapshots, gauge records between them and checkpoints. Every
  // result file fetched while it runs opens, lists its snapshots and reads its gauges; so does
  // every checkpoint's copy.
  const auto dir = test_support::fresh_dir("resume_fetch");
  auto s = test_support::example("dam_break_boulders.json", 0.06);
  s.set_output_interval(0.01);
  s.set_gauge_interval(0.0005);
  s.mutable_particles()->set_spacing(0.015);
  s.mutable_checkpoints()->set_interval(0.01);
  test_support::DaemonProcess daemon(dir / "data");
  client::Client c(daemon.address());
  const auto run = c.submit(s);
  std::size_t fetched = 0, last_snapshots = 0, checkpoint_copies = 0;
  while (c.get(run.id()).state() != v1::SUCCEEDED) {
    ASSERT_NE(c.get(run.id()).state(), v1::FAILED) << c.get(run.id()).message();
    const auto file = dir / "fetched.h5";
    if (test_support::code_of([&] { c.download_result(run.id(), file); }) != grpc::StatusCode::OK)
      continue;  // not written yet
    const auto snapshots = io::list_snapshots(file);
    EXPECT_GE(snapshots.size(), last_snapshots);
    last_snapshots = snapshots.size();
    const auto gauges = io::read_series(file, "/gauges");
    for (const auto& g : gauges) EXPECT_EQ(g.values.size(), gauges.front().values.size());
    ++fetched;
    std::error_code ec;
    for (const auto& entry :
         fs::directory_iterator(fs::path(run.result_dir()) / "checkpoints", ec)) {
      if (!entry.path().extension().empty()) continue;  // .partial or .removed
      try {
        EXPECT_GE(io::list_snapshots(entry.path() / "result.h5").size(), 1u);
        ++checkpoint_copies;
      } catch (const std::runtime_error& e) {
        // Renamed away after it was listed (by the rotation, or with the whole checkpoints
        // folder when the run ends): fine; anything else is not.
        EXPECT_FALSE(fs::exists(entry.path())) << e.what();
      }
    }
  }
  std::printf("fetched %zu result files and read %zu checkpoint copies during the run\n", fetched,
              checkpoint_copies);
  EXPECT_GE(fetched, 3u) << "the run ended before the fetches could overlap it";
  EXPECT_GT(checkpoint_copies, 0u);
  test_support::remove_dir(dir);
}
