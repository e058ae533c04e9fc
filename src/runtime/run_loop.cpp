#include "debris/runtime/run_loop.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <stdexcept>

#include "debris/scenario/build.hpp"
#include "debris/scenario/load.hpp"
#include "debris/v1/scenario.pb.h"

namespace debris::runtime {

namespace {

using io::write_atomically;

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

ProgressReport progress_of(const Simulation& simulation, const RunLoopOptions& options,
                           Clock::time_point start, double dt) {
  return {simulation.step_count(), simulation.time(), options.end_time, seconds_since(start), dt,
          simulation.diagnostics()};
}

// A quadrilateral mesh was written once; particles (polyvertex) move and leave the domain,
// so their current mesh goes with every snapshot, and so do the boulders.
void write_snapshot(Simulation& simulation, io::ResultFile& result, RunObserver& observer) {
  const auto fields = simulation.fields();
  const io::BodySet bodies = simulation.bodies();
  if (result.topology() == io::Topology::polyvertex) {
    result.write_snapshot(simulation.mesh(), simulation.time(), simulation.step_count(), fields,
                          simulation.diagnostics(), bodies.count() > 0 ? &bodies : nullptr);
  } else {
    result.write_snapshot(simulation.time(), simulation.step_count(), fields,
                          simulation.diagnostics());
  }
  SnapshotReport report{result.snapshot_count() - 1, simulation.time(), {}};
  for (const auto& f : fields) report.fields.push_back(f.name);
  observer.on_snapshot(report);
}

// After the first step: a warning when the run would need more than 1e7 steps at that step's
// size (a stiff limit, e.g. a regularised earth pressure's viscous one), so that its user can
// cancel and change the scenario instead of waiting.
void report_step_count(const Simulation& simulation, const RunLoopOptions& options, double dt,
                       RunObserver& observer) {
  constexpr double kManySteps = 1e7;
  const double remaining = (options.end_time - simulation.time()) / dt;
  if (!(remaining > kManySteps)) return;
  char text[200];
  std::snprintf(text, sizeof text,
                "at the first step's dt = %.3g s this run needs about %.2g steps to t = %g s", dt,
                remaining, options.end_time);
  observer.on_log(LogLevel::warning, text);
}

// Logs the simulation's warning when one appears (warned false -> true); a warning that
// persists is not repeated, one that clears and comes back is.
void report_warning(const Simulation& simulation, RunObserver& observer, bool& warned) {
  const std::string warning = simulation.state_warning();
  if (!warning.empty() && !warned) {
    observer.on_log(LogLevel::warning, "t = " + std::to_string(simulation.time()) + " s, step " +
                                           std::to_string(simulation.step_count()) + ": " +
                                           warning);
  }
  warned = !warning.empty();
}

}  // namespace

RunLoopOptions loop_options(const v1::Scenario& scenario) {
  RunLoopOptions o{scenario.end_time(),
                   scenario.output_interval(),
                   {scenario.output_times().begin(), scenario.output_times().end()}};
  if (scenario.has_gauge_interval()) o.gauge_interval = scenario.gauge_interval();
  const auto& c = scenario.checkpoints();
  o.checkpoints.enabled = !c.has_enabled() || c.enabled();
  o.checkpoints.interval = c.has_interval() ? c.interval() : 0.1 * scenario.end_time();
  o.checkpoints.wall_interval = c.has_wall_interval() ? c.wall_interval() : 600.0;
  o.checkpoints.keep = c.has_keep() ? c.keep() : 2;
  return o;
}

std::vector<double> output_schedule(const RunLoopOptions& options) {
  std::vector<double> times(options.output_times.begin(), options.output_times.end());
  const auto count = static_cast<long>(std::ceil(options.end_time / options.output_interval));
  for (long k = 1; k <= count; ++k)
    times.push_back(std::min(options.end_time, static_cast<double>(k) * options.output_interval));
  std::sort(times.begin(), times.end());
  // Times within this of each other are one output (round-off in t += dt).
  const double tolerance = 1e-9 * options.output_interval;
  std::vector<double> unique;
  for (double t : times)
    if (t > tolerance && t <= options.end_time + tolerance &&
        (unique.empty() || t - unique.back() > tolerance))
      unique.push_back(t);
  return unique;
}

RunOutcome run_loop(Simulation& simulation, io::ResultFile& result, const RunLoopOptions& options,
                    RunObserver& observer, std::stop_token stop, std::stop_token pause,
                    const LoopState* resumed) {
  const auto start = Clock::now();
  const auto schedule = output_schedule(options);
  const double tolerance = 1e-9 * options.output_interval;
  LoopState loop = resumed ? *resumed : LoopState{};
  // Gauges at t = 0 and then once per gauge interval (the first step at or past each multiple).
  const double gauge_interval =
      options.gauge_interval > 0 ? options.gauge_interval : 0.1 * options.output_interval;
  const auto record_gauges = [&] {
    if (simulation.time() < loop.next_gauge - tolerance) return;
    const auto gauges = simulation.gauges();
    if (!gauges.empty()) result.append_gauges(simulation.time(), simulation.step_count(), gauges);
    loop.next_gauge = (std::floor(simulation.time() / gauge_interval + 1e-9) + 1) * gauge_interval;
  };
  // Checkpoints once either interval has passed since the last (or since the start).
  const CheckpointOptions& checkpoints = options.checkpoints;
  const auto next_multiple = [](double t, double interval) {
    return interval > 0 ? (std::floor(t / interval + 1e-9) + 1) * interval
                        : std::numeric_limits<double>::infinity();
  };
  double next_checkpoint = next_multiple(simulation.time(), checkpoints.interval);
  auto last_checkpoint = Clock::now();
  const auto checkpoint = [&] {
    const CheckpointInfo info = write_checkpoint(checkpoints, simulation, result, loop);
    next_checkpoint = next_multiple(simulation.time(), checkpoints.interval);
    last_checkpoint = Clock::now();
    observer.on_log(LogLevel::info, "checkpoint " + info.directory.filename().string() +
                                        " at t = " + std::to_string(info.time) + " s");
  };
  const auto checkpoint_due = [&] {
    return checkpoints.enabled && (simulation.time() >= next_checkpoint - tolerance ||
                                   (checkpoints.wall_interval > 0 &&
                                    seconds_since(last_checkpoint) >= checkpoints.wall_interval));
  };
  // Snapshot k (k >= 1) is written at schedule[k - 1]: a resumed run goes on from the first
  // output time whose snapshot is not in the restored file.
  std::size_t first_output = 0;
  if (resumed) {
    first_output = static_cast<std::size_t>(std::max(result.snapshot_count() - 1, 0));
    observer.on_log(LogLevel::info,
                    "resumed from the checkpoint at t = " + std::to_string(simulation.time()) +
                        " s, step " + std::to_string(simulation.step_count()));
  } else {
    result.write_mesh(simulation.mesh());
    record_gauges();
    write_snapshot(simulation, result, observer);
  }
  observer.on_progress(progress_of(simulation, options, start, loop.dt));
  auto last_report = Clock::now();
  for (std::size_t k = first_output; k < schedule.size(); ++k) {
    const double t_output = schedule[k];
    while (simulation.time() < t_output - tolerance) {
      if (stop.stop_requested()) {
        write_snapshot(simulation, result, observer);
        observer.on_progress(progress_of(simulation, options, start, loop.dt));
        return RunOutcome::cancelled;
      }
      if (pause.stop_requested()) {
        if (checkpoints.enabled) checkpoint();
        return RunOutcome::paused;
      }
      double dt = simulation.stable_time_step();
      if (!(dt > 0.0) || std::isnan(dt))
        throw std::runtime_error("time step " + std::to_string(dt) + " at step " +
                                 std::to_string(simulation.step_count()) + " is not positive");
      dt = std::min(dt, t_output - simulation.time());
      simulation.advance(dt);
      loop.dt = dt;
      if (loop.first_step) report_step_count(simulation, options, dt, observer);
      loop.first_step = false;
      if (!simulation.state_is_finite()) {
        const std::string problem = simulation.state_problem();
        throw std::runtime_error("the state became non-finite at step " +
                                 std::to_string(simulation.step_count()) +
                                 ", t = " + std::to_string(simulation.time()) + " s" +
                                 (problem.empty() ? "" : ": " + problem));
      }
      record_gauges();
      if (std::chrono::duration<double>(Clock::now() - last_report).count() >=
          options.progress_interval_s) {
        observer.on_progress(progress_of(simulation, options, start, loop.dt));
        report_warning(simulation, observer, loop.warned);
        last_report = Clock::now();
      }
      if (checkpoint_due()) checkpoint();
    }
    write_snapshot(simulation, result, observer);
    observer.on_progress(progress_of(simulation, options, start, loop.dt));
    report_warning(simulation, observer, loop.warned);
    last_report = Clock::now();
  }
  return RunOutcome::completed;
}

RunOutcome run_scenario(const v1::Scenario& scenario, const std::filesystem::path& directory,
                        const std::string& run_id, RunObserver& observer, std::stop_token stop,
                        std::stop_token pause, bool resumable) {
  std::filesystem::create_directories(directory);
  const auto json = scenario::to_json(scenario);
  write_atomically(directory / "scenario.json", json + '\n');
  auto simulation = scenario::build_simulation(scenario);
  observer.on_log(LogLevel::info, "built " + simulation->summary());
  RunLoopOptions options = loop_options(scenario);
  options.checkpoints.enabled = options.checkpoints.enabled && resumable;
  options.checkpoints.directory = directory / "checkpoints";
  options.checkpoints.fingerprint = json;
  const auto result_path = directory / "result.h5";
  std::optional<CheckpointInfo> found;
  if (options.checkpoints.enabled) {
    std::string skipped;
    found = find_checkpoint(options.checkpoints, skipped);
    if (!skipped.empty()) observer.on_log(LogLevel::warning, "checkpoints not used: " + skipped);
  }
  const auto remove_checkpoints = [&] { runtime::remove_checkpoints(options.checkpoints); };
  std::optional<LoopState> loop;
  if (found) {
    try {
      loop = restore_checkpoint(*found, *simulation, result_path);
    } catch (const std::exception& e) {
      observer.on_log(LogLevel::warning, "cannot resume from checkpoint " +
                                             found->directory.filename().string() + " (" +
                                             e.what() + "); the run starts again from t = 0");
      simulation = scenario::build_simulation(scenario);
    }
  }
  if (!loop) remove_checkpoints();
  try {
    RunOutcome outcome;
    if (loop) {
      io::ResultFile result(result_path, io::ResultFile::Existing{});
      outcome = run_loop(*simulation, result, options, observer, stop, pause, &*loop);
    } else {
      io::ResultFile result(result_path, {run_id, simulation->summary(), json});
      outcome = run_loop(*simulation, result, options, observer, stop, pause);
    }
    // A finished run needs its checkpoints no more.
    if (outcome != RunOutcome::paused) remove_checkpoints();
    return outcome;
  } catch (...) {
    remove_checkpoints();  // a failed run is not resumed
    throw;
  }
}

}  // namespace debris::runtime
