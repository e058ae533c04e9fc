#include "debris/shallow/output.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace debris::shallow {

std::vector<io::Field> state_fields(const std::vector<double>& h, const std::vector<double>& hu,
                                    const std::vector<double>& hv, std::vector<double> u,
                                    std::vector<double> v) {
  return {{"depth", "m", h},
          {"velocity_x", "m/s", std::move(u)},
          {"velocity_y", "m/s", std::move(v)},
          {"momentum_x", "m^2/s", hu},
          {"momentum_y", "m^2/s", hv}};
}

bool state_is_finite(const std::vector<double>& h, const std::vector<double>& hu,
                     const std::vector<double>& hv) {
  const auto finite = [](const std::vector<double>& a) {
    return std::all_of(a.begin(), a.end(), [](double x) { return std::isfinite(x); });
  };
  return finite(h) && finite(hu) && finite(hv);
}

void save_state(io::CheckpointWriter& out, const std::vector<double>& h,
                const std::vector<double>& hu, const std::vector<double>& hv, double time,
                long steps, double outflow) {
  out.put("shallow/h", h);
  out.put("shallow/hu", hu);
  out.put("shallow/hv", hv);
  out.put("shallow/time", time);
  out.put("shallow/steps", steps);
  out.put("shallow/outflow", outflow);
}

void load_state(const io::CheckpointReader& in, const StateRecord& state) {
  auto h = in.vector<double>("shallow/h");
  if (h.size() != state.h.size())
    throw std::runtime_error("the checkpoint has " + std::to_string(h.size()) +
                             " depth values, this scenario's grid " +
                             std::to_string(state.h.size()));
  auto hu = in.vector<double>("shallow/hu"), hv = in.vector<double>("shallow/hv");
  if (hu.size() != h.size() || hv.size() != h.size())
    throw std::runtime_error("the checkpoint's momentum and depth differ in size");
  state.h.swap(h);
  state.hu.swap(hu);
  state.hv.swap(hv);
  in.get("shallow/time", state.time);
  in.get("shallow/steps", state.steps);
  in.get("shallow/outflow", state.outflow);
}

}  // namespace debris::shallow
