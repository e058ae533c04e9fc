#include "debris/shallow/output.hpp"

#include <algorithm>
#include <cmath>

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

}  // namespace debris::shallow
