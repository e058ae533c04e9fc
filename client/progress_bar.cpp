#include "progress_bar.hpp"

#include <algorithm>
#include <cstdio>

namespace debris::client {

std::string progress_line(const v1::Progress& p, int bar_width) {
  const double fraction =
      p.end_time() > 0 ? std::clamp(p.sim_time() / p.end_time(), 0.0, 1.0) : 0.0;
  const int filled = static_cast<int>(fraction * bar_width + 0.5);
  std::string bar = "[" + std::string(filled, '#') + std::string(bar_width - filled, '.') + "]";
  // ETA assumes the remaining simulated time costs what the elapsed part did.
  char eta[32] = "--";
  if (fraction > 1e-6 && fraction < 1.0)
    std::snprintf(eta, sizeof eta, "%.1f s", p.wall_seconds() * (1.0 - fraction) / fraction);
  else if (fraction >= 1.0)
    std::snprintf(eta, sizeof eta, "0 s");
  char text[256];
  std::snprintf(text, sizeof text, "%s %5.1f%%  t %.3f/%.3f s  step %ld  wall %.1f s  ETA %s",
                bar.c_str(), 100.0 * fraction, p.sim_time(), p.end_time(),
                static_cast<long>(p.step()), p.wall_seconds(), eta);
  return text;
}

}  // namespace debris::client
