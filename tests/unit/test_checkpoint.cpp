// Checkpoints: the archive format, each model's continuation from a checkpoint bit for bit, and
// a run paused (or cut short) and resumed through run_scenario.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <stop_token>

#include "debris/io/checkpoint.hpp"
#include "debris/runtime/run_loop.hpp"
#include "debris/scenario/build.hpp"
#include "debris/scenario/load.hpp"
#include "debris/v1/scenario.pb.h"
#include "result_compare.hpp"

namespace fs = std::filesystem;
using namespace debris;

namespace {

// A directory of this test's own (ctest -j runs the tests side by side).
fs::path fresh_dir(const std::string& name) {
  const std::string test = ::testing::UnitTest::GetInstance()->current_test_info()->name();
  const auto dir = fs::temp_directory_path() / ("debris_checkpoint_" + name + "_" + test);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

v1::Scenario example(const std::string& file) {
  return scenario::load_scenario_file(fs::path(DEBRIS_SOURCE_DIR) / "examples" / file);
}

// The flume examples at a coarse resolution.
v1::Scenario flume(const std::string& file) {
  auto s = example(file);
  auto* grid = s.mutable_shallow()->mutable_grid();
  if (file == "flume.json") {
    grid->set_cells_x(108);
    grid->set_cells_y(18);
  } else {
    auto* smpm = s.mutable_shallow()->mutable_numerics()->mutable_smpm();
    smpm->set_subdomains_x(18);
    smpm->set_subdomains_y(3);
  }
  return s;
}

}  // namespace

TEST(CheckpointArchive, RoundTripsValuesArraysAndText) {
  const auto dir = fresh_dir("archive");
  io::CheckpointWriter out;
  out.put("a/doubles", std::vector<double>{1.5, -0.0, 1e-300});
  out.put("a/empty", std::vector<long>{});
  out.put("b/step", 1234L);
  out.put("c/text", std::string("scenario {\n}"));
  out.write(dir / "state.ckpt");
  EXPECT_FALSE(fs::exists(dir / "state.ckpt.tmp")) << "the temporary file is renamed";
  const io::CheckpointReader in(dir / "state.ckpt");
  EXPECT_TRUE(test_support::same_bits(in.vector<double>("a/doubles"), {1.5, -0.0, 1e-300}));
  EXPECT_TRUE(in.vector<long>("a/empty").empty());
  EXPECT_EQ(in.value<long>("b/step"), 1234);
  EXPECT_EQ(in.text("c/text"), "scenario {\n}");
  EXPECT_FALSE(in.has("d"));
  try {
    (void)in.value<double>("d/missing");
    FAIL() << "read a missing entry";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("d/missing"), std::string::npos) << e.what();
  }
  try {
    (void)in.value<int>("b/step");
    FAIL() << "read a long as an int";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("b/step"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(CheckpointArchive, DamagedTruncatedAndForeignFilesAreRefused) {
  const auto dir = fresh_dir("damaged");
  io::CheckpointWriter out;
  out.put("x", std::vector<double>(1000, 2.0));
  out.write(dir / "good.ckpt");
  std::string bytes;
  {
    std::ifstream in(dir / "good.ckpt", std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  const auto write = [&](const std::string& name, const std::string& data) {
    std::ofstream(dir / name, std::ios::binary) << data;
    return dir / name;
  };
  std::string flipped = bytes;
  flipped[bytes.size() / 2] ^= 1;
  const auto refused = [](const fs::path& path, const std::string& reason) {
    try {
      io::CheckpointReader in(path);
      return false;
    } catch (const std::runtime_error& e) {
      return std::string(e.what()).find(reason) != std::string::npos;
    }
  };
  EXPECT_TRUE(refused(write("flipped.ckpt", flipped), "checksum"));
  EXPECT_TRUE(refused(write("short.ckpt", bytes.substr(0, bytes.size() - 100)), "checksum"));
  EXPECT_TRUE(refused(write("empty.ckpt", ""), "not a debris checkpoint"));
  EXPECT_TRUE(refused(write("text.ckpt", "hello, world, not a checkpoint at all"),
                      "not a debris checkpoint"));
  EXPECT_TRUE(refused(dir / "missing.ckpt", "cannot open"));
  fs::remove_all(dir);
}

namespace {

// Every diagnostic but the measurements (timings) of `a` and `b`, bit for bit.
void expect_same_diagnostics(const runtime::Simulation& a, const runtime::Simulation& b,
                             const char* when) {
  const auto diagnostics_a = a.diagnostics(), diagnostics_b = b.diagnostics();
  ASSERT_EQ(diagnostics_a.size(), diagnostics_b.size()) << when;
  for (std::size_t d = 0; d < diagnostics_a.size(); ++d) {
    if (test_support::is_measurement(diagnostics_a[d].first)) continue;
    EXPECT_TRUE(test_support::same_bits({diagnostics_a[d].second}, {diagnostics_b[d].second}))
        << diagnostics_a[d].first << " " << when;
  }
}

// Runs `steps` steps of a simulation built from `scenario`, checkpoints it, runs `more` steps;
// a second simulation built from the same scenario loads the checkpoint and runs the same
// `more`: every field, diagnostic, gauge and body agrees bit for bit.
void expect_continuation(const v1::Scenario& scenario, int steps, int more) {
  const auto dir = fresh_dir("continuation");
  auto first = scenario::build_simulation(scenario);
  for (int k = 0; k < steps; ++k) first->advance(first->stable_time_step());
  io::CheckpointWriter out;
  first->save_state(out);
  out.write(dir / "state.ckpt");
  auto second = scenario::build_simulation(scenario);
  second->load_state(io::CheckpointReader(dir / "state.ckpt"));
  ASSERT_EQ(second->time(), first->time());
  ASSERT_EQ(second->step_count(), first->step_count());
  // The resumed run reports at once what the run reported at the checkpoint.
  expect_same_diagnostics(*first, *second, "at the checkpoint");
  for (int k = 0; k < more; ++k) {
    const double dt = first->stable_time_step();
    ASSERT_EQ(second->stable_time_step(), dt) << "step " << k << " after the checkpoint";
    first->advance(dt);
    second->advance(dt);
  }
  const auto fields_a = first->fields(), fields_b = second->fields();
  ASSERT_EQ(fields_a.size(), fields_b.size());
  for (std::size_t f = 0; f < fields_a.size(); ++f)
    EXPECT_TRUE(test_support::same_bits(fields_a[f].values, fields_b[f].values))
        << fields_a[f].name;
  EXPECT_TRUE(test_support::same_bits(first->mesh().nodes, second->mesh().nodes));
  expect_same_diagnostics(*first, *second, "after the checkpoint");
  const auto gauges_a = first->gauges(), gauges_b = second->gauges();
  ASSERT_EQ(gauges_a.size(), gauges_b.size());
  for (std::size_t g = 0; g < gauges_a.size(); ++g)
    EXPECT_TRUE(test_support::same_bits({gauges_a[g].value}, {gauges_b[g].value}))
        << gauges_a[g].name;
  const auto bodies_a = first->bodies(), bodies_b = second->bodies();
  EXPECT_TRUE(test_support::same_bits(bodies_a.centres, bodies_b.centres));
  for (std::size_t f = 0; f < bodies_a.fields.size(); ++f)
    EXPECT_TRUE(test_support::same_bits(bodies_a.fields[f].values, bodies_b.fields[f].values))
        << "boulders/" << bodies_a.fields[f].name;
  fs::remove_all(dir);
}

}  // namespace

TEST(Checkpoint, FiniteVolumeContinuesBitForBit) {
  expect_continuation(flume("flume.json"), 40, 40);
}

TEST(Checkpoint, SpectralContinuesBitForBit) {
  expect_continuation(flume("flume_smpm.json"), 20, 20);
}

TEST(Checkpoint, ParticlesWithBouldersContinueBitForBit) {
  // Boulders on the floor (DEM contact history) and one in the collapsing column.
  auto s = example("dam_break_boulders.json");
  expect_continuation(s, 30, 30);
}

TEST(Checkpoint, ALoadIntoAnotherScenarioIsRefused) {
  const auto dir = fresh_dir("foreign");
  auto coarse = scenario::build_simulation(flume("flume.json"));
  io::CheckpointWriter out;
  coarse->save_state(out);
  out.write(dir / "state.ckpt");
  auto finer = flume("flume.json");
  finer.mutable_shallow()->mutable_grid()->set_cells_x(216);
  auto other = scenario::build_simulation(finer);
  EXPECT_THROW(other->load_state(io::CheckpointReader(dir / "state.ckpt")), std::runtime_error);
  auto particles = scenario::build_simulation(example("dam_break_boulders.json"));
  EXPECT_THROW(particles->load_state(io::CheckpointReader(dir / "state.ckpt")), std::runtime_error);
  fs::remove_all(dir);
}

namespace {

// Pauses the run once snapshot `after` is written; counts what it saw.
class PauseAfter final : public runtime::RunObserver {
 public:
  explicit PauseAfter(int after) : after_(after) {}
  void on_snapshot(const runtime::SnapshotReport& s) override {
    snapshots.push_back(s.index);
    if (s.index == after_) pause.request_stop();
  }
  void on_log(runtime::LogLevel, const std::string& text) override { logs.push_back(text); }
  std::stop_source pause;
  std::vector<int> snapshots;
  std::vector<std::string> logs;

 private:
  int after_;
};

}  // namespace

TEST(Checkpoint, APausedRunResumesToTheResultOfAnUninterruptedOne) {
  const auto dir = fresh_dir("pause");
  auto s = flume("flume.json");
  s.set_end_time(0.5);
  s.clear_output_times();
  s.set_output_interval(0.1);
  s.mutable_checkpoints()->set_interval(0.07);  // between snapshots
  s.mutable_checkpoints()->set_keep(3);
  runtime::RunObserver quiet;
  std::stop_source never;
  ASSERT_EQ(runtime::run_scenario(s, dir / "whole", "whole", quiet, never.get_token()),
            runtime::RunOutcome::completed);
  EXPECT_FALSE(fs::exists(dir / "whole/checkpoints")) << "a finished run keeps no checkpoints";

  // Paused after snapshot 2 (t = 0.2 s): a checkpoint there; resumed, it ends as the whole run.
  PauseAfter paused(2);
  ASSERT_EQ(runtime::run_scenario(s, dir / "paused", "paused", paused, never.get_token(),
                                  paused.pause.get_token(), true),
            runtime::RunOutcome::paused);
  int folders = 0;
  for (const auto& entry : fs::directory_iterator(dir / "paused/checkpoints"))
    folders += entry.is_directory();
  EXPECT_EQ(folders, 3) << "checkpoints at t = 0.07, 0.14 and the pause; keep = 3";
  PauseAfter resumed(-1);
  ASSERT_EQ(
      runtime::run_scenario(s, dir / "paused", "paused", resumed, never.get_token(), {}, true),
      runtime::RunOutcome::completed);
  EXPECT_EQ(resumed.snapshots, (std::vector<int>{3, 4, 5}));
  test_support::expect_same_results(dir / "whole/result.h5", dir / "paused/result.h5");
  EXPECT_FALSE(fs::exists(dir / "paused/checkpoints"));

  // Killed after snapshot 4, with only an older checkpoint on disk: the result file has more
  // than the checkpoint; the run goes back to the checkpoint and ends the same.
  PauseAfter killed(4);
  ASSERT_EQ(runtime::run_scenario(s, dir / "killed", "killed", killed, never.get_token(),
                                  killed.pause.get_token(), true),
            runtime::RunOutcome::paused);
  std::vector<fs::path> checkpoints;
  for (const auto& entry : fs::directory_iterator(dir / "killed/checkpoints"))
    checkpoints.push_back(entry.path());
  std::sort(checkpoints.begin(), checkpoints.end());
  ASSERT_EQ(checkpoints.size(), 3u);
  fs::remove_all(checkpoints.back());  // as if killed before the pause's checkpoint
  // The newest left is damaged: it is skipped, with a warning, for the one before.
  std::ofstream(checkpoints[1] / "state.ckpt", std::ios::binary | std::ios::trunc) << "torn";
  PauseAfter again(-1);
  ASSERT_EQ(runtime::run_scenario(s, dir / "killed", "killed", again, never.get_token(), {}, true),
            runtime::RunOutcome::completed);
  bool warned = false;
  for (const auto& line : again.logs) warned |= line.find("checkpoints not used") == 0;
  EXPECT_TRUE(warned);
  test_support::expect_same_results(dir / "whole/result.h5", dir / "killed/result.h5");

  // Another scenario in a folder with checkpoints is not resumed from them: it starts at t = 0.
  PauseAfter first(1);
  ASSERT_EQ(runtime::run_scenario(s, dir / "foreign", "foreign", first, never.get_token(),
                                  first.pause.get_token(), true),
            runtime::RunOutcome::paused);
  auto changed = s;
  changed.set_end_time(0.4);
  PauseAfter other(-1);
  ASSERT_EQ(runtime::run_scenario(changed, dir / "foreign", "foreign", other, never.get_token(), {},
                                  true),
            runtime::RunOutcome::completed);
  EXPECT_EQ(other.snapshots.front(), 0);
  EXPECT_EQ(io::list_snapshots(dir / "foreign/result.h5").size(), 5u);
  fs::remove_all(dir);
}
