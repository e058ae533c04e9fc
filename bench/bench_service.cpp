// Service latency: the time from SubmitRun returning to the run's first progress event, and
// the wall time of the example flume through the daemon (one worker, all cores).
#include <benchmark/benchmark.h>

#include <chrono>

#include "../tests/service/daemon_process.hpp"
#include "client.hpp"
#include "debris/scenario/load.hpp"

namespace {

using Clock = std::chrono::steady_clock;

debris::test_support::DaemonProcess& daemon() {
  static debris::test_support::DaemonProcess d(
      std::filesystem::temp_directory_path() / ("debris_bench_" + std::to_string(getpid())), 1, 0);
  return d;
}

debris::v1::Scenario example() {
  return debris::scenario::load_scenario_file(std::filesystem::path(DEBRIS_SOURCE_DIR) /
                                              "examples/flume.json");
}

void BM_SubmitToFirstProgress(benchmark::State& state) {
  debris::client::Client c(daemon().address());
  auto scenario = example();
  scenario.set_end_time(0.01);
  scenario.clear_output_times();
  scenario.set_output_interval(0.01);
  for (auto _ : state) {
    const auto start = Clock::now();
    const auto run = c.submit(scenario);
    c.watch(run.id(), 0, [](const debris::v1::RunEvent& e) { return !e.has_progress(); });
    state.SetIterationTime(std::chrono::duration<double>(Clock::now() - start).count());
    c.watch(run.id(), 0, [](const debris::v1::RunEvent&) { return true; });  // let it finish
  }
}
BENCHMARK(BM_SubmitToFirstProgress)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(20);

void BM_ExampleFlumeThroughDaemon(benchmark::State& state) {
  debris::client::Client c(daemon().address());
  const auto scenario = example();
  for (auto _ : state) {
    const auto start = Clock::now();
    const auto run = c.submit(scenario);
    c.watch(run.id(), 0, [](const debris::v1::RunEvent&) { return true; });
    state.SetIterationTime(std::chrono::duration<double>(Clock::now() - start).count());
    if (c.get(run.id()).state() != debris::v1::SUCCEEDED) state.SkipWithError("run failed");
  }
}
BENCHMARK(BM_ExampleFlumeThroughDaemon)->UseManualTime()->Unit(benchmark::kSecond)->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
