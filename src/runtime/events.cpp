#include "debris/runtime/events.hpp"

namespace debris::runtime {

v1::Progress to_proto(const ProgressReport& p) {
  v1::Progress out;
  out.set_step(p.step);
  out.set_sim_time(p.sim_time);
  out.set_end_time(p.end_time);
  out.set_wall_seconds(p.wall_seconds);
  out.set_dt(p.dt);
  for (const auto& [name, value] : p.diagnostics) {
    auto* d = out.add_diagnostics();
    d->set_name(name);
    d->set_value(value);
  }
  return out;
}

}  // namespace debris::runtime
