#pragma once
// The operator's limits on what a run may ask for, checked when it is submitted (and the
// wall time while it runs). Zero: no limit.
#include <string>

#include "debris/v1/scenario.pb.h"

namespace debris::server {

struct Limits {
  double max_points = 0;        // fluid particles and boulders, cells, or SMPM nodes
  double max_sim_time = 0;      // end_time, s
  double max_output_bytes = 0;  // the estimate of result.h5 (scenario::problem_size)
  double max_wall_seconds = 0;  // a run running longer is stopped and FAILED, results kept
  int max_active_runs = 0;      // queued and running runs per user
};

// The first limit the scenario exceeds, as "<option> <limit>: <what the scenario asks>", or
// empty when it is within all of them.
std::string exceeded_limit(const Limits& limits, const v1::Scenario& scenario);

}  // namespace debris::server
