#pragma once
// Scenarios and small helpers shared by the service tests.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>

#include "client.hpp"
#include "debris/scenario/load.hpp"

namespace debris::test_support {

// The example flume at a chosen resolution and end time, with `snapshots` after t = 0.
inline v1::Scenario flume(int cells_x, int cells_y, double end_time, int snapshots = 5) {
  auto s = scenario::load_scenario_file(std::filesystem::path(DEBRIS_SOURCE_DIR) /
                                        "examples/flume.json");
  s.set_end_time(end_time);
  s.clear_output_times();
  s.set_output_interval(end_time / snapshots);
  s.mutable_shallow()->mutable_grid()->set_cells_x(cells_x);
  s.mutable_shallow()->mutable_grid()->set_cells_y(cells_y);
  return s;
}

// An example scenario (examples/<file>) shortened to end_time, with one snapshot after t = 0.
inline v1::Scenario example(const std::string& file, double end_time) {
  auto s =
      scenario::load_scenario_file(std::filesystem::path(DEBRIS_SOURCE_DIR) / "examples" / file);
  s.set_end_time(end_time);
  s.set_output_interval(end_time);
  s.clear_output_times();
  return s;
}

// The status code of a call (OK if it does not throw).
inline grpc::StatusCode code_of(const std::function<void()>& call) {
  try {
    call();
  } catch (const client::ClientError& e) {
    return e.code();
  }
  return grpc::StatusCode::OK;
}

// Polls the run until it has finished (SUCCEEDED, FAILED or CANCELLED); throws after `limit`.
inline v1::Run wait_final(client::Client& c, const std::string& id,
                          std::chrono::seconds limit = std::chrono::seconds(120)) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < deadline) {
    auto run = c.get(id);
    if (run.state() == v1::SUCCEEDED || run.state() == v1::FAILED || run.state() == v1::CANCELLED)
      return run;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  throw std::runtime_error("run " + id + " did not finish in time");
}

inline std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace debris::test_support
