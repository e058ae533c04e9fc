#pragma once
// Output of the depth-integrated state, shared by both discretisations.
#include <vector>

#include "debris/io/mesh.hpp"

namespace debris::shallow {

// The fields every shallow snapshot has: depth, velocity and momentum, in the solver's order.
std::vector<io::Field> state_fields(const std::vector<double>& h, const std::vector<double>& hu,
                                    const std::vector<double>& hv, std::vector<double> u,
                                    std::vector<double> v);

// True when no value of h, hu, hv is NaN or infinite.
bool state_is_finite(const std::vector<double>& h, const std::vector<double>& hu,
                     const std::vector<double>& hv);

}  // namespace debris::shallow
