#pragma once
// Output and checkpoints of the depth-integrated state, shared by both discretisations.
#include <vector>

#include "debris/io/checkpoint.hpp"
#include "debris/io/mesh.hpp"

namespace debris::shallow {

// The fields every shallow snapshot has: depth, velocity and momentum, in the solver's order.
std::vector<io::Field> state_fields(const std::vector<double>& h, const std::vector<double>& hu,
                                    const std::vector<double>& hv, std::vector<double> u,
                                    std::vector<double> v);

// True when no value of h, hu, hv is NaN or infinite.
bool state_is_finite(const std::vector<double>& h, const std::vector<double>& hu,
                     const std::vector<double>& hv);

// The state both discretisations checkpoint: h, hu, hv in the solver's order, time, step count
// and the volume that has left.
struct StateRecord {
  std::vector<double>&h, &hu, &hv;
  double& time;
  long& steps;
  double& outflow;
};
void save_state(io::CheckpointWriter& out, const std::vector<double>& h,
                const std::vector<double>& hu, const std::vector<double>& hv, double time,
                long steps, double outflow);
// Throws std::runtime_error when the checkpoint's node or cell count differs from the state's.
void load_state(const io::CheckpointReader& in, const StateRecord& state);

}  // namespace debris::shallow
