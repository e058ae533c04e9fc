#pragma once
// The weakly compressible SPH fluid solver (physics/sph-dem.md sections 3-5, 8, 11): particles
// sorted by cell, Adami walls, the fluid pair loop, symplectic position-Verlet time stepping
// with the acoustic, viscous and force limits.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "debris/coupling/boulder_backstop.hpp"
#include "debris/coupling/boulder_markers.hpp"
#include "debris/dem/system.hpp"
#include "debris/runtime/simulation.hpp"
#include "debris/sph/config.hpp"
#include "debris/sph/equation_of_state.hpp"
#include "debris/sph/fluid_forces.hpp"
#include "debris/sph/neighbour_grid.hpp"
#include "debris/sph/particles.hpp"
#include "debris/sph/plate_walls.hpp"

namespace debris::sph {

// The neighbour grid of a run: cells of half the support over the domain and, along closed
// axes, every marker; searches reach the support plus half the skin. Throws
// std::invalid_argument (e.g. for a periodic axis too short for the search).
GridGeometry neighbour_grid(const Config& config, const MarkerSet& markers);

// The DEM boulders of a run (physics/sph-dem.md sections 9, 10): spheres, the DEM's plane walls
// and contact settings. The solver takes gravity, the periodic axes and the box from the SPH
// configuration, and gives each sphere boundary markers on the fluid's lattice through
// `lattice_point` (a fluid particle's position).
struct Boulders {
  dem::DemConfig contacts;
  dem::SphereSet spheres;
  dem::Walls walls;
  dem::Vec3 lattice_point{};
  // Per sphere: its position and velocity are gauges (empty: none tracked).
  std::vector<unsigned char> tracked;
  // Per DEM wall (planes, then triangles, then segments): the scenario wall it belongs to (its
  // contact loads join that wall's gauge; empty: DEM wall k is wall k).
  std::vector<std::uint16_t> wall_owner;
};

class ParticleSolver final : public runtime::Simulation {
 public:
  // Takes the initial fluid particles (positions, density, mass set; velocities may be set),
  // the wall markers and the boulders (none by default). Throws std::invalid_argument for an
  // inconsistent configuration.
  ParticleSolver(const Config& config, ParticleSet fluid, MarkerSet markers,
                 Boulders boulders = {});
  ~ParticleSolver() override;

  std::string summary() const override;
  double time() const override { return time_; }
  long step_count() const override { return steps_; }
  double stable_time_step() const override;
  void advance(double dt) override;
  runtime::Diagnostics diagnostics() const override;
  io::Mesh mesh() const override;
  std::vector<runtime::Field> fields() const override;
  // The boulders: centres, radius, velocity, angular velocity, orientation, and the SPH force
  // and torque of the last evaluation.
  io::BodySet bodies() const override;
  // Per boulder: the SPH force and torque and the contact force (tracked ones also their
  // position and velocity); the boulders' energies; per wall the force of the fluid (the
  // reactions on its markers) and of the boulders; tracked particles' positions.
  std::vector<io::Gauge> gauges() const override;
  // The fluid in its current order with its cell ranges, the boulders' DEM state, and the
  // integrator's and sort's memory; after load_state the wall and boulder markers and every
  // force are evaluated again from that state, as the step that wrote it left them.
  void save_state(io::CheckpointWriter& out) const override;
  void load_state(const io::CheckpointReader& in) override;
  // False at a NaN or infinite position, velocity or density, or a density <= 0.
  bool state_is_finite() const override;
  // The first such particle: its id, position and the offending value.
  std::string state_problem() const override;
  std::string state_warning() const override;

  const ParticleSet& fluid() const { return fluid_; }
  const MarkerSet& markers() const { return markers_; }
  const GridGeometry& grid() const { return grid_; }
  // The boulders' DEM system (null without boulders), their markers, and the SPH force and
  // torque on each boulder at the last force evaluation (section 10.1), one per sphere.
  const dem::DemSystem* boulders() const { return dem_.get(); }
  const coupling::BoulderMarkers& boulder_markers() const { return boulder_markers_; }
  const std::vector<dem::Vec3>& boulder_sph_force() const;
  const std::vector<dem::Vec3>& boulder_sph_torque() const;
  // With Config::record_wall_impulse: the impulse the walls have given the fluid (through their
  // markers, at the half step that moves it) and the boulders (through DEM contacts) so far.
  dem::Vec3 wall_impulse() const;
  // DEM steps taken inside the SPH steps so far (section 9.4).
  long dem_step_count() const { return dem_steps_; }
  const TaitEquation& equation_of_state() const { return eos_; }
  double smoothing_length() const { return h_; }
  // Fluid that left along a closed axis: through an open side of the domain, or through every
  // marker layer of a wall (removed at the end of its step).
  long removed_count() const { return removed_count_; }
  double removed_mass() const { return removed_mass_; }
  // Ordered interacting pairs of the last force evaluation, and evaluations so far.
  long last_pair_count() const { return pairs_; }
  // Wall time of the last evaluation's fluid interaction loop (fluid_forces and the plates),
  // without the pressure update and the extrapolation to the markers.
  double last_interaction_seconds() const { return force_seconds_; }
  long sort_count() const { return sorts_; }
  // Bytes held by particle, marker and grid arrays (not output buffers).
  std::size_t bytes() const;
  // Replace the fluid velocities (an initial velocity field); forces are re-evaluated.
  void set_velocity(const std::vector<double>& vx, const std::vector<double>& vy,
                    const std::vector<double>& vz);
  // Benchmark hook: one force evaluation of the current state (EOS, markers, pair loop); the
  // boulders' loads with it (reduced in the pair loop) when `boulder_loads`, else when asked
  // for (update_boulder_loads).
  void evaluate_forces(bool boulder_loads = false);

 private:
  struct TimeStepLimits {
    double acoustic, viscous, force, growth;  // s; infinite where the limit does not apply
  };
  TimeStepLimits time_step_limits() const;
  void sort_particles();
  void wrap_periodic();
  void remove_escaped();
  double max_speed() const;
  void update_pressure();
  // Places the boulder markers at the DEM state advanced by `ahead` seconds at constant
  // velocity (the predictor's half step; 0: the state itself).
  void place_boulder_markers(double ahead);
  // Builds the DEM system and the markers; drops the fluid inside the spheres.
  void add_boulders(Boulders boulders);
  // DEM sub-steps over dt with the SPH loads held (section 9.4); updates the boulders'
  // accelerations for the markers.
  void advance_boulders(double dt);
  // Holds where they are the boulders that have left the grid along a closed axis (wholly
  // beyond it: no fluid can reach them), so that their fall neither limits the step nor runs on.
  void hold_escaped_boulders();
  // Whether boulder b lies wholly outside the grid along a closed axis.
  bool boulder_escaped(std::size_t b) const;
  // The boulders' SPH loads at the last force evaluation, from the reactions on their markers
  // (section 10.1), into boulder_force_ and boulder_torque_. The half step's evaluation sums
  // them in the pair loop, for the DEM sub-steps; at other evaluations they are computed here
  // once when first needed (the output at the end of a step).
  void update_boulder_loads() const;
  // Adds the backstop's loads of the last evaluation to boulder_force_ (central: no torque).
  void add_backstop_loads() const;

  Config config_;
  double h_;
  std::vector<Plate> plates_;  // unit normals
  PlateIntegrals plate_integrals_;
  PlateLoads plate_loads_;  // of the last evaluation
  double backstop_dt_ = 0;  // the time step that sets the plates' backstop stiffness
  TaitEquation eos_;
  FluidForceParameters force_parameters_;
  GridGeometry grid_;
  ParticleSet fluid_;
  MarkerSet markers_;
  CellRanges fluid_cells_, marker_cells_;
  std::vector<std::uint8_t> near_walls_;  // groups_near_markers of the wall markers
  std::vector<long> wall_groups_;         // cell_groups of the wall markers
  std::unique_ptr<dem::DemSystem> dem_;
  coupling::BoulderMarkers boulder_markers_;
  // The backstop's stiffness K = 0.1 m_min/dt^2 (section 10.1.4), its loads at the last
  // evaluation, and the part of the boulders' SPH loads it carried at the last step's half step.
  double boulder_backstop_stiffness_ = 0;
  coupling::BackstopLoads boulder_backstop_;
  double boulder_backstop_share_ = 0;
  mutable std::vector<dem::Vec3> boulder_force_, boulder_torque_;
  mutable bool boulder_loads_current_ = false;
  // The total SPH force on the boulders at the last step's half step (none before a first step
  // of this object): the `boulder_sph_force_*` diagnostics.
  std::optional<dem::Vec3> step_sph_force_;
  std::vector<dem::Vec3> boulder_acceleration_, boulder_angular_acceleration_;
  long dem_steps_ = 0;
  dem::Vec3 fluid_wall_impulse_{};
  std::vector<unsigned char> tracked_boulders_;
  std::vector<std::uint16_t> wall_owner_;
  int wall_count_ = 0;  // scenario walls: the largest wall index of a marker or plane + 1

  double time_ = 0, last_dt_ = 0, drift_ = 0;
  long steps_ = 0, pairs_ = 0, fewest_neighbours_ = 0, sorts_ = 0;
  double force_seconds_ = 0;  // wall time of the last interaction loop
  long removed_count_ = 0;
  double removed_mass_ = 0;
};

}  // namespace debris::sph
