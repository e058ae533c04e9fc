#pragma once
// The Simulation interface: what the run loop needs of a solver. Solvers own physics only;
// the run loop owns time, output cadence and cancellation.
#include <string>
#include <utility>
#include <vector>

#include "debris/io/checkpoint.hpp"
#include "debris/io/mesh.hpp"
#include "debris/io/result_file.hpp"

namespace debris::runtime {

// Named scalar diagnostics, in a fixed order (mass first).
using Diagnostics = std::vector<std::pair<std::string, double>>;

using Field = io::Field;

class Simulation {
 public:
  virtual ~Simulation() = default;
  // Model, solver and resolution in words, e.g. "shallow/finite_volume 432 x 72 cells".
  virtual std::string summary() const = 0;
  virtual double time() const = 0;
  virtual long step_count() const = 0;
  // The largest stable step from the current state (CFL and friends).
  virtual double stable_time_step() const = 0;
  // Advance the state by dt (dt <= stable_time_step()).
  virtual void advance(double dt) = 0;
  virtual Diagnostics diagnostics() const = 0;
  virtual io::Mesh mesh() const = 0;
  virtual std::vector<Field> fields() const = 0;
  // Gauges: scalar time series recorded more often than snapshots (forces on boulders and
  // walls, tracked positions), the same names in the same order every time; none by default.
  virtual std::vector<io::Gauge> gauges() const { return {}; }
  // Rigid bodies to write with each snapshot (the DEM boulders); none by default.
  virtual io::BodySet bodies() const { return {}; }
  // Checkpoints: everything the rest of the run depends on (state, time, step count, the
  // time-step controller's memory, contact history, particle order), so that a simulation built
  // from the same scenario continues bit for bit after load_state. load_state throws
  // std::runtime_error when the checkpoint does not fit this simulation (naming what differs).
  virtual void save_state(io::CheckpointWriter& out) const = 0;
  virtual void load_state(const io::CheckpointReader& in) = 0;
  // False once any state value is NaN or infinite (or otherwise unphysical, e.g. a density
  // <= 0).
  virtual bool state_is_finite() const = 0;
  // What is wrong when state_is_finite() is false, naming the value (e.g. "particle 17 at
  // (0.1, 0, 0.2) m: density -3 kg/m^3"); empty when the solver has nothing to add.
  virtual std::string state_problem() const { return {}; }
  // A condition the run may go on with but its user should know of (e.g. "max |v|/c_0 =
  // 0.13 exceeds 0.1: ..."); empty when there is none. The run loop logs it as a warning
  // when it appears, and again only after it has cleared.
  virtual std::string state_warning() const { return {}; }
};

}  // namespace debris::runtime
