#include "limits.hpp"

#include <cstdio>

#include "debris/scenario/build.hpp"

namespace debris::server {

namespace {
std::string number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", v);
  return text;
}
}  // namespace

std::string exceeded_limit(const Limits& limits, const v1::Scenario& scenario) {
  const auto size = scenario::problem_size(scenario);
  if (limits.max_points > 0 && size.points > limits.max_points)
    return "--max-points " + number(limits.max_points) + ": the scenario has about " +
           number(size.points) + (scenario.has_particles() ? " particles" : " cells or nodes");
  if (limits.max_sim_time > 0 && scenario.end_time() > limits.max_sim_time)
    return "--max-sim-time " + number(limits.max_sim_time) + " s: end_time is " +
           number(scenario.end_time()) + " s";
  if (limits.max_output_bytes > 0 && size.output_bytes > limits.max_output_bytes)
    return "--max-output-bytes " + number(limits.max_output_bytes) + ": " +
           std::to_string(size.snapshots) + " snapshots of " + number(size.points) +
           " points would write about " + number(size.output_bytes) + " bytes";
  return "";
}

}  // namespace debris::server
