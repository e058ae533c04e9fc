#pragma once
// Plain description of a depth-integrated run, built from the scenario by scenario/build.
#include <functional>
#include <memory>
#include <vector>

#include "debris/terrain/surface.hpp"

namespace debris::shallow {

enum class EarthPressureMode { constant, active_passive, regularised };
enum class BoundaryType { slip_wall, no_slip_wall, outflow };
enum class Limiter { minmod, mc };

struct EarthPressureConfig {
  EarthPressureMode mode = EarthPressureMode::constant;
  double constant_value = 1.0;       // k for the constant mode
  double divergence_scale = 0.0;     // eps_div (1/s); > 0
  bool hydrostatic_at_rest = false;  // k = 1 where |u| < speed_at_rest
  double speed_at_rest = 0.0;        // u_eps (m/s)
  // The regularised k(div) linearly implicit (smpm/implicit_pressure.hpp,
  // fv/implicit_pressure.hpp), without the explicit viscous time-step limit. A scenario
  // defaults it to true.
  bool implicit = false;
  // Its conjugate gradients stop at this preconditioned residual, relative to the right-hand
  // side's: the correction's own error, well below the scheme's first-order error in time.
  double implicit_tolerance = 1e-4;
};

struct Boundaries {
  BoundaryType x_min = BoundaryType::slip_wall;
  BoundaryType x_max = BoundaryType::slip_wall;
  BoundaryType y_min = BoundaryType::slip_wall;
  BoundaryType y_max = BoundaryType::slip_wall;
};

struct GridConfig {
  double x_min = 0, x_max = 1, y_min = 0, y_max = 1;
  int cells_x = 1, cells_y = 1;
};

enum class TimeIntegrator { ssp_rk43, ssp_rk3 };

// The SMPM shock filter (smpm/shock_filter.hpp): where the share of the modes from N/2 up in a
// subdomain's depth exceeds 10^(threshold - width), a filter of order p_s and strength up to
// alpha_s (reached at 10^(threshold + width)) is applied after the regular one.
struct ShockFilterConfig {
  bool enabled = false;
  int order = 2;            // p_s
  double strength = 36.84;  // alpha_s
  double threshold = -3.0;  // s0 (log10 of the share)
  double width = 1.0;       // kappa
};

// Subcell finite-volume blending of the SMPM (smpm/subcell.hpp): alpha = 1 in subdomains
// holding a wet/dry front, a modal sensor capped at max_blend elsewhere.
struct SubcellConfig {
  bool enabled = true;
  // The cap of the modal sensor's alpha. Hennemann et al. (2021) cap at 0.5 for gas dynamics;
  // here 1: on the coarse flume (27 x 2 subdomains, no-slip) the fastest node then runs at
  // 1.07 m/s in 1363 steps, against 1.49 m/s in 1514 steps with 0.5 (release bound 3.3 m/s).
  double max_blend = 1.0;
};

// The spectral multidomain penalty discretisation (physics/depth-integrated.md section 4).
struct SmpmConfig {
  int order = 8;                   // polynomial degree N (2..16)
  int subdomains_x = 1;            // Sub_x uniform subdomains along x over the grid rectangle
  int subdomains_y = 1;            // Sub_y across
  int filter_order = 12;           // p of sigma_k = exp(-alpha (k/N)^p)
  double filter_strength = 36.84;  // alpha = -ln(1e-16)
  bool interfacial_averaging = false;
  ShockFilterConfig shock_filter;
  SubcellConfig subcell;
  TimeIntegrator integrator = TimeIntegrator::ssp_rk43;
};

struct Config {
  std::shared_ptr<const terrain::Surface> surface;
  GridConfig grid;  // the rectangle; cells_x, cells_y are the finite-volume resolution
  double internal_friction = 0.0;  // phi_int (rad)
  double bed_friction = 0.0;       // delta (rad)
  double density = 1550.0;         // kg/m^3, reporting only
  EarthPressureConfig earth_pressure;
  double beta = 1.0;  // momentum correction factor
  Boundaries boundaries;
  double cfl = 0.45;       // 0.45 finite volume, 0.5 SSP-RK(4,3), 0.25 SSP-RK3 by default
  double dry_depth = 0.0;  // h_dry (m); > 0
  Limiter limiter = Limiter::minmod;
  bool curvature = true;  // kappa u^2 in the basal normal stress
  double gravity = 9.81;
  SmpmConfig smpm;
  // Initial bed-normal depth at the bed point (x, y) (m), sampled at the cell centres or nodes.
  std::function<double(double, double)> initial_depth;
};

}  // namespace debris::shallow
