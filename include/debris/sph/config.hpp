#pragma once
// Configuration of the particle (SPH) model: what scenario/build fills in and the solver reads.
#include <array>
#include <cstdint>
#include <vector>

#include "debris/sph/kernels.hpp"

namespace debris::sph {

// A Newtonian fluid (physics/sph-dem.md sections 4.2-4.4).
struct FluidMaterial {
  double reference_density = 1000.0;  // rho_0, kg/m^3
  double sound_speed = 0.0;           // c_0, m/s (scenario: given, or from a Mach number)
  double gamma = 7.0;                 // Tait exponent
  double background_pressure = 0.0;   // p_0, Pa
  double viscosity = 1e-3;            // dynamic viscosity mu, Pa s (0: inviscid)
};

enum class LaminarViscosity { none, morris };
// Density diffusion: none, Molteni & Colagrossi (2009), or its hydrostatic correction by
// Fourtakas et al. (2019) (physics/sph-dem.md section 4.1).
enum class DensityDiffusion { none, molteni, fourtakas };

struct Numerics {
  KernelType kernel = KernelType::wendland_c2;
  double h_over_dx = 1.3;  // smoothing length h / particle spacing dx (section 3)
  DensityDiffusion density_diffusion = DensityDiffusion::molteni;
  double delta = 0.1;   // delta of the density diffusion term (section 4.1)
  double alpha = 0.01;  // Monaghan artificial viscosity alpha_Pi (section 4.3)
  double beta = 0.0;    // and beta_Pi
  LaminarViscosity laminar = LaminarViscosity::morris;
  bool no_slip_walls = true;      // ghost velocity 2 v_wall - v_tilde (section 4.4); else free slip
  double cfl = 0.25;              // acoustic limit coefficient: dt <= cfl h / (c_max + U_max)
  double viscous_number = 0.125;  // dt <= viscous_number h^2 / nu
  double force_number = 0.25;     // dt <= force_number sqrt(h / |a|_max)
  double skin = 0.1;              // grid skin as a fraction of the support (rebuild criterion)
};

// An axis-aligned box [lower, upper].
struct Box {
  std::array<double, 3> lower{}, upper{};
};

// A DEM plate bounding the fluid (sections 5, 10.3): an infinite fixed plane with its normal
// into the fluid (normalised by the solver); `wall` is its scenario wall (gauges).
struct Plate {
  std::array<double, 3> point{}, normal{};
  std::uint16_t wall = 0;
};

struct Config {
  double spacing = 0.0;  // dx, m
  FluidMaterial fluid;
  Numerics numerics;
  std::array<double, 3> gravity{0.0, 0.0, -9.81};  // body force per unit mass, m/s^2
  // The simulation box: fluid leaving it along a closed axis (beyond the wall markers, where
  // there are any) is removed and counted; periodic axes wrap.
  Box domain;
  std::array<bool, 3> periodic{};
  // Fluid particle ids whose positions are gauges.
  std::vector<std::uint32_t> tracked_particles;
  // Accumulate the impulse of the walls on fluid and boulders as the integrator applies it
  // (wall_impulse(); one more pass over the wall markers per step, for conservation checks).
  bool record_wall_impulse = false;
  // Plates bounding the fluid through the virtual particle (plate_walls.hpp), besides markers.
  std::vector<Plate> plates;
};

}  // namespace debris::sph
