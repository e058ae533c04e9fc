#pragma once
// One line of progress: percent of simulated time, steps, wall time, ETA.
#include <string>

#include "debris/v1/service.pb.h"

namespace debris::client {

std::string progress_line(const v1::Progress& progress, int bar_width = 30);

}  // namespace debris::client
