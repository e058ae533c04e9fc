#pragma once
// Run-loop reports in the API's terms (debris.v1 messages), for the daemon and the CLI.
#include "debris/runtime/run_loop.hpp"
#include "debris/v1/service.pb.h"

namespace debris::runtime {

v1::Progress to_proto(const ProgressReport& report);

}  // namespace debris::runtime
