#pragma once
// Particle storage as structure of arrays (physics/sph-dem.md sections 2, 13): one array per
// quantity, all in the same order, so that the pair loops stream through memory. The order is
// the cell order of the neighbour grid (neighbour_grid.hpp), refreshed by `permute`.
#include <cstdint>
#include <string>
#include <vector>

#include "debris/io/checkpoint.hpp"

namespace debris::sph {

// What a particle is; the pair loops dispatch on it once per particle set, never per pair.
enum class Phase : std::uint8_t { fluid = 0, soil = 1 };

// Bit flags per particle.
enum ParticleFlag : std::uint8_t { flag_none = 0, flag_remove = 1 };

// The SPH continua (fluid now, soil later): state, start-of-step copies for the integrator,
// rates, and bookkeeping. About 190 bytes per particle.
struct ParticleSet {
  // Position, velocity, acceleration (m, m/s, m/s^2).
  std::vector<double> x, y, z, vx, vy, vz, ax, ay, az;
  // Velocity at the start of the step (the symplectic corrector needs v^n, not x^n; section 11).
  std::vector<double> vx_n, vy_n, vz_n;
  // Density (kg/m^3), its value at the start of the step, its rate (kg/m^3/s), pressure (Pa),
  // local sound speed (m/s), mass (kg).
  std::vector<double> density, density_n, density_rate, pressure, sound_speed, mass;
  // Cell of the neighbour grid at the last sort (the pair loops read it).
  std::vector<std::uint32_t> cell;
  // Identity that survives sorting and removal; material index into the scenario's list.
  std::vector<std::uint32_t> id;
  std::vector<Phase> phase;
  std::vector<std::uint8_t> material, flags;

  std::size_t size() const { return x.size(); }
  void resize(std::size_t n);
  void reserve(std::size_t n);
  void shrink_to_fit();
  // Appends one particle at rest with the given density and mass; returns its index.
  std::size_t add(double px, double py, double pz, double rho, double m, Phase p,
                  std::uint8_t material_index, std::uint32_t identity);
  // Reorders every array: new index k takes old index order[k].
  void permute(const std::vector<std::uint32_t>& order);
  // Removes the particles with flag_remove, keeping the order of the others; returns how many.
  std::size_t remove_flagged();
  // Bytes held by the arrays (capacity), for the memory figure.
  std::size_t bytes() const;
  // Every array, in its current order, as checkpoint entries <prefix><k>; load replaces them
  // (std::runtime_error when the entries do not form a particle set of this build).
  void save(io::CheckpointWriter& out, const std::string& prefix) const;
  void load(const io::CheckpointReader& in, const std::string& prefix);
};

// Boundary markers of fixed walls (Adami et al. 2012; section 5): positions, the wall's rigid
// velocity, and what the extrapolation from the fluid gives them each evaluation.
struct MarkerSet {
  std::vector<double> x, y, z;
  // Rigid velocity of the wall at the marker (continuity) and the ghost velocity of the
  // no-slip condition v_ghost = 2 v_wall - v_tilde (viscous terms).
  std::vector<double> wall_vx, wall_vy, wall_vz, ghost_vx, ghost_vy, ghost_vz;
  // Extrapolated pressure, density from the inverse EOS and its sound speed, volume dx^3.
  std::vector<double> pressure, density, sound_speed, volume;
  std::vector<std::uint32_t> cell;
  // Which wall of the scenario the marker belongs to (its loads are that wall's gauge).
  std::vector<std::uint16_t> wall;

  std::size_t size() const { return x.size(); }
  std::size_t add(double px, double py, double pz, double v);
  void resize(std::size_t n);
  void shrink_to_fit();
  void permute(const std::vector<std::uint32_t>& order);
  std::size_t bytes() const;
};

}  // namespace debris::sph
