// HLLC finite-volume solver (physics/depth-integrated.md sections 1-3, 5).
#include "debris/shallow/fv/solver.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "debris/shallow/config_check.hpp"
#include "debris/shallow/equations.hpp"
#include "debris/shallow/friction.hpp"
#include "debris/shallow/fv/hllc.hpp"
#include "debris/shallow/output.hpp"
#include "debris/shallow/time_step.hpp"

namespace debris::shallow::fv {
namespace {

[[noreturn]] void invalid(const std::string& what) {
  throw std::invalid_argument("shallow finite-volume solver: " + what);
}

const Config& validated(const Config& c) {
  const GridConfig& g = c.grid;
  if (g.cells_x < 1 || g.cells_y < 1) invalid("cells_x and cells_y must be >= 1");
  check_common(c, "shallow finite-volume solver");
  return c;
}

// Limited half increment of a cell from its two one-sided differences (section 5: minmod;
// MC = monotonised central, van Leer 1977).
template <Limiter L>
double limited_half_slope(double d_minus, double d_plus) {
  if (d_minus * d_plus <= 0) return 0.0;
  const double sign = d_minus > 0 ? 1.0 : -1.0;
  const double a = std::abs(d_minus), b = std::abs(d_plus);
  if constexpr (L == Limiter::minmod) {
    return 0.5 * sign * std::min(a, b);
  } else {
    return 0.5 * sign * std::min({2.0 * a, 2.0 * b, 0.5 * (a + b)});
  }
}

// d q / d s by central differences over wet neighbours, one-sided next to a dry one (section 5).
double wet_derivative(const std::vector<double>& q, int c, int c_minus, int c_plus, bool wet_minus,
                      bool wet_plus, double inv_d) {
  if (wet_minus && wet_plus) return 0.5 * (q[c_plus] - q[c_minus]) * inv_d;
  if (wet_plus) return (q[c_plus] - q[c]) * inv_d;
  if (wet_minus) return (q[c] - q[c_minus]) * inv_d;
  return 0.0;
}

// Sum of per-row partial sums in row order: deterministic for any thread count.
template <typename RowTerm>
double row_sum(int rows, RowTerm term) {
  std::vector<double> partial(static_cast<std::size_t>(rows));
#pragma omp parallel for schedule(static)
  for (int j = 0; j < rows; ++j) partial[j] = term(j);
  double total = 0;
  for (double p : partial) total += p;
  return total;
}

}  // namespace

FiniteVolumeSolver::FiniteVolumeSolver(const Config& config)
    : config_(validated(config)),
      earth_pressure_(config.earth_pressure, config.internal_friction, config.bed_friction),
      nx_(config.grid.cells_x),
      ny_(config.grid.cells_y),
      x_min_(config.grid.x_min),
      y_min_(config.grid.y_min),
      dx_((config.grid.x_max - config.grid.x_min) / config.grid.cells_x),
      dy_((config.grid.y_max - config.grid.y_min) / config.grid.cells_y),
      tan_delta_(std::tan(config.bed_friction)),
      h_dry_(config.dry_depth),
      beta_(config.beta) {
  const std::size_t n = static_cast<std::size_t>(nx_) * ny_;
  const std::size_t nxf = static_cast<std::size_t>(nx_ + 1) * ny_;
  const std::size_t nyf = static_cast<std::size_t>(nx_) * (ny_ + 1);
  const terrain::Surface& surface = *config_.surface;
  const double g = config_.gravity;
  g_x_.resize(n);
  g_z_.resize(n);
  kappa_.resize(n);
  bed_.resize(n);
  for (int j = 0; j < ny_; ++j) {
    for (int i = 0; i < nx_; ++i) {
      const int c = cell(i, j);
      const double x = cell_x(i), y = cell_y(j);
      const double zeta = surface.inclination(x, y);
      g_x_[c] = g * std::sin(zeta);  // g_x = g sin(zeta) (section 1)
      g_z_[c] = g * std::cos(zeta);  // g_z = g cos(zeta) (section 1)
      kappa_[c] = config_.curvature ? surface.curvature(x, y) : 0.0;
      bed_[c] = surface.elevation(x, y);
      has_bed_ = has_bed_ || bed_[c] != 0.0;
    }
  }
  g_z_xface_.resize(nxf);
  for (int j = 0; j < ny_; ++j) {
    for (int i = 0; i <= nx_; ++i) {
      g_z_xface_[j * (nx_ + 1) + i] =
          g * std::cos(surface.inclination(x_min_ + i * dx_, cell_y(j)));
    }
  }
  g_z_yface_.resize(nyf);
  for (int j = 0; j <= ny_; ++j) {
    for (int i = 0; i < nx_; ++i) {
      g_z_yface_[j * nx_ + i] = g * std::cos(surface.inclination(cell_x(i), y_min_ + j * dy_));
    }
  }
  for (Conserved* q : {&state_, &stage_}) {
    q->h.assign(n, 0.0);
    q->hu.assign(n, 0.0);
    q->hv.assign(n, 0.0);
  }
  for (int j = 0; j < ny_; ++j) {
    for (int i = 0; i < nx_; ++i) {
      const double h = config_.initial_depth(cell_x(i), cell_y(j));
      if (!(h >= 0) || !std::isfinite(h)) invalid("initial depth must be finite and >= 0");
      state_.h[cell(i, j)] = h;
    }
  }
  for (std::vector<double>* a : {&u_, &v_, &eta_, &k_, &rate_h_, &rate_hu_, &rate_hv_, &impulse_}) {
    a->assign(n, 0.0);
  }
  wet_.assign(n, 0);
  for (Slopes* s : {&slope_x_, &slope_y_}) {
    for (std::vector<double>* a : {&s->h, &s->eta, &s->u, &s->v}) a->assign(n, 0.0);
  }
  for (auto [f, size] : {std::pair{&flux_x_, nxf}, std::pair{&flux_y_, nyf}}) {
    for (std::vector<double>* a : {&f->mass, &f->normal_minus, &f->normal_plus, &f->tangential}) {
      a->assign(size, 0.0);
    }
  }
  if (config_.earth_pressure.implicit && earth_pressure_.mode() == EarthPressureMode::regularised) {
    implicit_ =
        std::make_unique<ImplicitPressure>(CellGrid{nx_, ny_, dx_, dy_, config_.boundaries});
    for (std::vector<double>* a :
         {&div_n_, &k_frozen_, &slope_n_, &a_, &w_x_, &w_y_, &z_x_, &z_y_}) {
      a->assign(n, 0.0);
    }
    fixed_.assign(n, 0);
  }
}

std::string FiniteVolumeSolver::summary() const {
  return "shallow/finite_volume " + std::to_string(nx_) + " x " + std::to_string(ny_) + " cells";
}

void FiniteVolumeSolver::set_state(const std::vector<double>& h, const std::vector<double>& hu,
                                   const std::vector<double>& hv) {
  const std::size_t n = state_.h.size();
  if (h.size() != n || hu.size() != n || hv.size() != n) invalid("set_state: size mismatch");
  state_.h = h;
  state_.hu = hu;
  state_.hv = hv;
}

void FiniteVolumeSolver::save_state(io::CheckpointWriter& out) const {
  shallow::save_state(out, state_.h, state_.hu, state_.hv, time_, steps_, outflow_);
}

void FiniteVolumeSolver::load_state(const io::CheckpointReader& in) {
  shallow::load_state(in, {state_.h, state_.hu, state_.hv, time_, steps_, outflow_});
}

// ---- reconstruction ---------------------------------------------------------------------

FiniteVolumeSolver::Side FiniteVolumeSolver::side(const Conserved& q, const Slopes& s, int c,
                                                  double sign) const {
  // MUSCL face values of h, eta = h + b, u, v; face bed b = eta_face - h_face (Audusse 2004).
  const double h = q.h[c] + sign * s.h[c];
  const double eta = eta_[c] + sign * s.eta[c];
  return {h, eta - h, u_[c] + sign * s.u[c], v_[c] + sign * s.v[c], k_[c]};
}

FiniteVolumeSolver::Side FiniteVolumeSolver::ghost(Side inner, BoundaryType type, Axis axis) {
  double& normal = axis == Axis::x ? inner.u : inner.v;
  double& tangential = axis == Axis::x ? inner.v : inner.u;
  switch (type) {
    case BoundaryType::slip_wall:  // reflect the normal momentum
      normal = -normal;
      break;
    case BoundaryType::no_slip_wall:  // reflect both components
      normal = -normal;
      tangential = -tangential;
      break;
    case BoundaryType::outflow:  // copy
      break;
  }
  return inner;
}

void FiniteVolumeSolver::compute_primitives(const Conserved& q) {
  const int n = nx_ * ny_;
#pragma omp for schedule(static)
  for (int c = 0; c < n; ++c) {
    const double h = q.h[c];
    const bool wet = h >= h_dry_ && h > 0;  // dry: h < h_dry, u = v = 0 (section 4.4)
    wet_[c] = wet;
    u_[c] = wet ? q.hu[c] / h : 0.0;
    v_[c] = wet ? q.hv[c] / h : 0.0;
    eta_[c] = h + bed_[c];
  }
}

template <Limiter L>
void FiniteVolumeSolver::compute_slopes_and_k(const Conserved& q) {
  const double inv_dx = 1.0 / dx_, inv_dy = 1.0 / dy_;
  const bool needs_divergence = earth_pressure_.mode() != EarthPressureMode::constant;
  // Zero slope in dry cells and next to dry or missing neighbours (section 5).
  const auto set_slopes = [&](Slopes& s, int c, int cm, int cp, bool smooth) {
    double dh = 0, de = 0, du = 0, dv = 0;
    if (smooth) {
      dh = limited_half_slope<L>(q.h[c] - q.h[cm], q.h[cp] - q.h[c]);
      de = limited_half_slope<L>(eta_[c] - eta_[cm], eta_[cp] - eta_[c]);
      du = limited_half_slope<L>(u_[c] - u_[cm], u_[cp] - u_[c]);
      dv = limited_half_slope<L>(v_[c] - v_[cm], v_[cp] - v_[c]);
      if (q.h[c] - std::abs(dh) < 0) dh = de = du = dv = 0;  // no negative face depth
    }
    s.h[c] = dh;
    s.eta[c] = de;
    s.u[c] = du;
    s.v[c] = dv;
  };
#pragma omp for collapse(2) schedule(static)
  for (int j = 0; j < ny_; ++j) {
    for (int i = 0; i < nx_; ++i) {
      const int c = cell(i, j);
      const bool wet = wet_[c];
      const int w = c - 1, e = c + 1, s = c - nx_, n = c + nx_;
      const bool wet_w = i > 0 && wet_[w], wet_e = i < nx_ - 1 && wet_[e];
      const bool wet_s = j > 0 && wet_[s], wet_n = j < ny_ - 1 && wet_[n];
      set_slopes(slope_x_, c, w, e, wet && wet_w && wet_e);
      set_slopes(slope_y_, c, s, n, wet && wet_s && wet_n);
      if (!wet) {
        k_[c] = EarthPressure::dry_value;  // dry nodes take k = 1 (section 2)
        continue;
      }
      if (freeze_k_) {
        k_[c] = k_frozen_[c];  // k^n - c^n div^n (implicit k(div))
        continue;
      }
      double div = 0;
      if (needs_divergence) {
        // div = (d_x(hu) - u d_x h)/h + (d_y(hv) - v d_y h)/h (section 2)
        const double dx_hu = wet_derivative(q.hu, c, w, e, wet_w, wet_e, inv_dx);
        const double dx_h = wet_derivative(q.h, c, w, e, wet_w, wet_e, inv_dx);
        const double dy_hv = wet_derivative(q.hv, c, s, n, wet_s, wet_n, inv_dy);
        const double dy_h = wet_derivative(q.h, c, s, n, wet_s, wet_n, inv_dy);
        div = (dx_hu - u_[c] * dx_h + dy_hv - v_[c] * dy_h) / q.h[c];
      }
      k_[c] = earth_pressure_.coefficient(div, std::hypot(u_[c], v_[c]));
    }
  }
}

// ---- fluxes -------------------------------------------------------------------------------

void FiniteVolumeSolver::face_flux(const Side& lo, const Side& hi, double g_z, Axis axis, bool wall,
                                   bool no_slip, FaceFluxes& out, int f) const {
  // Hydrostatic reconstruction h* = max(0, h + b - max(b_L, b_R)) (Audusse et al. 2004, eq. 2.6).
  const double b_star = std::max(lo.b, hi.b);
  const double h_lo = std::max(0.0, lo.h + lo.b - b_star);
  const double h_hi = std::max(0.0, hi.h + hi.b - b_star);
  const FaceParams p{g_z, beta_, h_dry_};
  const FaceState l{h_lo, lo.u, lo.v, lo.k}, r{h_hi, hi.u, hi.v, hi.k};
  const Flux flux = axis == Axis::x ? hllc_flux_x(l, r, p) : hllc_flux_y(l, r, p);
  const double normal = axis == Axis::x ? flux.hu : flux.hv;
  double mass = flux.h, tangential = axis == Axis::x ? flux.hv : flux.hu;
  if (wall) {
    mass = 0.0;  // walls carry no mass (section 5)
    tangential = 0.0;
    if (no_slip) {  // HLL transverse flux of the mirrored state: drag S h u_t (section 4.2)
      const Flux hll = axis == Axis::x ? hll_flux_x(l, r, p) : hll_flux_y(l, r, p);
      tangential = axis == Axis::x ? hll.hv : hll.hu;
    }
  }
  out.mass[f] = mass;
  out.tangential[f] = tangential;
  // Per-side correction 1/2 k g_z (h_face^2 - h*^2) (Audusse et al. 2004, eq. 2.8).
  out.normal_minus[f] = normal + pressure(lo.k, g_z, lo.h) - pressure(lo.k, g_z, h_lo);
  out.normal_plus[f] = normal + pressure(hi.k, g_z, hi.h) - pressure(hi.k, g_z, h_hi);
}

void FiniteVolumeSolver::compute_x_fluxes(const Conserved& q) {
  const Boundaries& bc = config_.boundaries;
#pragma omp for collapse(2) schedule(static)
  for (int j = 0; j < ny_; ++j) {
    for (int i = 0; i <= nx_; ++i) {
      const int f = j * (nx_ + 1) + i;
      if (i == 0 || i == nx_) {
        const bool at_min = i == 0;
        const BoundaryType type = at_min ? bc.x_min : bc.x_max;
        const Side inner = side(q, slope_x_, cell(at_min ? 0 : nx_ - 1, j), at_min ? -1.0 : 1.0);
        const Side outer = ghost(inner, type, Axis::x);
        const bool wall = type != BoundaryType::outflow;
        const bool no_slip = type == BoundaryType::no_slip_wall;
        if (at_min) {
          face_flux(outer, inner, g_z_xface_[f], Axis::x, wall, no_slip, flux_x_, f);
        } else {
          face_flux(inner, outer, g_z_xface_[f], Axis::x, wall, no_slip, flux_x_, f);
        }
      } else {
        face_flux(side(q, slope_x_, cell(i - 1, j), 1.0), side(q, slope_x_, cell(i, j), -1.0),
                  g_z_xface_[f], Axis::x, false, false, flux_x_, f);
      }
    }
  }
}

void FiniteVolumeSolver::compute_y_fluxes(const Conserved& q) {
  const Boundaries& bc = config_.boundaries;
#pragma omp for collapse(2) schedule(static)
  for (int j = 0; j <= ny_; ++j) {
    for (int i = 0; i < nx_; ++i) {
      const int f = j * nx_ + i;
      if (j == 0 || j == ny_) {
        const bool at_min = j == 0;
        const BoundaryType type = at_min ? bc.y_min : bc.y_max;
        const Side inner = side(q, slope_y_, cell(i, at_min ? 0 : ny_ - 1), at_min ? -1.0 : 1.0);
        const Side outer = ghost(inner, type, Axis::y);
        const bool wall = type != BoundaryType::outflow;
        const bool no_slip = type == BoundaryType::no_slip_wall;
        if (at_min) {
          face_flux(outer, inner, g_z_yface_[f], Axis::y, wall, no_slip, flux_y_, f);
        } else {
          face_flux(inner, outer, g_z_yface_[f], Axis::y, wall, no_slip, flux_y_, f);
        }
      } else {
        face_flux(side(q, slope_y_, cell(i, j - 1), 1.0), side(q, slope_y_, cell(i, j), -1.0),
                  g_z_yface_[f], Axis::y, false, false, flux_y_, f);
      }
    }
  }
}

double FiniteVolumeSolver::boundary_outflow_rate() const {
  // Net volume rate leaving through the boundary faces (walls carry exactly zero).
  double rate = 0;
  for (int j = 0; j < ny_; ++j) {
    rate += (flux_x_.mass[j * (nx_ + 1) + nx_] - flux_x_.mass[j * (nx_ + 1)]) * dy_;
  }
  for (int i = 0; i < nx_; ++i) {
    rate += (flux_y_.mass[ny_ * nx_ + i] - flux_y_.mass[i]) * dx_;
  }
  return rate;
}

// ---- cell update --------------------------------------------------------------------------

double FiniteVolumeSolver::bed_source(const Conserved& q, const Slopes& s, int c,
                                      double inv_d) const {
  // Centred source -k g_z (h_l + h_r)/2 (b_r - b_l)/d (Audusse et al. 2004, second order).
  const Side l = side(q, s, c, -1.0), r = side(q, s, c, 1.0);
  return -k_[c] * g_z_[c] * 0.5 * (l.h + r.h) * (r.b - l.b) * inv_d;
}

template <FiniteVolumeSolver::Stage S>
void FiniteVolumeSolver::update_cells(const Conserved& from, Conserved& to, double dt) {
  const double inv_dx = 1.0 / dx_, inv_dy = 1.0 / dy_;
  const FaceFluxes& fx = flux_x_;
  const FaceFluxes& fy = flux_y_;
#pragma omp for collapse(2) schedule(static)
  for (int j = 0; j < ny_; ++j) {
    for (int i = 0; i < nx_; ++i) {
      const int c = cell(i, j);
      const int w = j * (nx_ + 1) + i, e = w + 1;  // x-faces of the cell
      const int s = j * nx_ + i, n = s + nx_;      // y-faces of the cell
      const double h_s = from.h[c];
      // Flux form of section 1 with the driving source g_x h.
      const double dh = -(fx.mass[e] - fx.mass[w]) * inv_dx - (fy.mass[n] - fy.mass[s]) * inv_dy;
      double dhu = -(fx.normal_minus[e] - fx.normal_plus[w]) * inv_dx -
                   (fy.tangential[n] - fy.tangential[s]) * inv_dy + g_x_[c] * h_s;
      double dhv = -(fx.tangential[e] - fx.tangential[w]) * inv_dx -
                   (fy.normal_minus[n] - fy.normal_plus[s]) * inv_dy;
      if (has_bed_) {
        dhu += bed_source(from, slope_x_, c, inv_dx);
        dhv += bed_source(from, slope_y_, c, inv_dy);
      }
      // Pi = dt tan(delta) N_b(q_s) from the sub-step's starting state (section 3).
      const double impulse =
          friction_impulse(dt, tan_delta_, basal_normal_stress(h_s, u_[c], g_z_[c], kappa_[c]));
      double h = 0;
      Momentum m;
      if constexpr (S == Stage::first) {
        // q1 = q^n + dt L(q^n), then the limited friction update.
        rate_h_[c] = dh;
        rate_hu_[c] = dhu;
        rate_hv_[c] = dhv;
        impulse_[c] = impulse;
        h = h_s + dt * dh;
        m = coulomb_limited(h, {from.hu[c] + dt * dhu, from.hv[c] + dt * dhv}, impulse, h_dry_);
      } else {
        // Heun: q^{n+1} = q^n + dt/2 (L(q^n) + L(q1)), friction as one limited update from q^n
        // with the mean impulse (equals the stage-wise form unless the cell stops this step).
        h = to.h[c] + 0.5 * dt * (rate_h_[c] + dh);
        m = coulomb_limited(
            h,
            {to.hu[c] + 0.5 * dt * (rate_hu_[c] + dhu), to.hv[c] + 0.5 * dt * (rate_hv_[c] + dhv)},
            0.5 * (impulse_[c] + impulse), h_dry_);
      }
      to.h[c] = h;
      to.hu[c] = m.hu;  // zero where h < h_dry (section 4.4)
      to.hv[c] = m.hv;
    }
  }
}

template <FiniteVolumeSolver::Stage S>
double FiniteVolumeSolver::substep(const Conserved& from, Conserved& to, double dt) {
  const bool mc = config_.limiter == Limiter::mc;
#pragma omp parallel
  {
    compute_primitives(from);
    if (mc) {
      compute_slopes_and_k<Limiter::mc>(from);
    } else {
      compute_slopes_and_k<Limiter::minmod>(from);
    }
    compute_x_fluxes(from);
    compute_y_fluxes(from);
    update_cells<S>(from, to, dt);
  }
  return boundary_outflow_rate();
}

void FiniteVolumeSolver::advance(double dt) {
  // SSP-RK2 (Heun), section 5: stage 1 writes q1 into stage_, the final stage writes q^{n+1}.
  if (implicit_) freeze_earth_pressure();
  const double rate_first = substep<Stage::first>(state_, stage_, dt);
  const double rate_final = substep<Stage::final>(stage_, state_, dt);
  if (implicit_) correct_earth_pressure(dt);
  outflow_ += 0.5 * dt * (rate_first + rate_final);
  time_ += dt;
  ++steps_;
}

void FiniteVolumeSolver::freeze_earth_pressure() {
  const long n = static_cast<long>(state_.h.size());
#pragma omp parallel for schedule(static)
  for (long c = 0; c < n; ++c) {
    const double h = state_.h[c];
    const bool wet = h >= h_dry_ && h > 0;
    w_x_[c] = wet ? state_.hu[c] / h : 0.0;  // u^n, 0 where dry (section 4.4)
    w_y_[c] = wet ? state_.hv[c] / h : 0.0;
  }
  cell_divergence(implicit_->grid(), w_x_.data(), w_y_.data(), div_n_.data());
#pragma omp parallel for schedule(static)
  for (long c = 0; c < n; ++c) {
    const double div = div_n_[c];
    // The stages take k(div^n) - c^n div^n with the chord c^n = (k(div^n) - k(0)) / div^n,
    // i.e. k(0); the correction adds c^n div^{n+1} (implicit_pressure.hpp). Dry cells: k = 1.
    const double speed = std::hypot(w_x_[c], w_y_[c]);
    slope_n_[c] = -earth_pressure_.chord_slope(div, speed);
    k_frozen_[c] = earth_pressure_.coefficient(div, speed) + slope_n_[c] * div;
  }
  freeze_k_ = true;
}

void FiniteVolumeSolver::correct_earth_pressure(double dt) {
  freeze_k_ = false;
  const long n = static_cast<long>(state_.h.size());
#pragma omp parallel for schedule(static)
  for (long c = 0; c < n; ++c) {
    const double h = state_.h[c];
    fixed_[c] = !(h >= h_dry_ && h > 0);           // dry cells keep u = 0
    w_x_[c] = fixed_[c] ? 0.0 : state_.hu[c] / h;  // u**
    w_y_[c] = fixed_[c] ? 0.0 : state_.hv[c] / h;
    a_[c] = fixed_[c] ? 0.0 : 0.5 * g_z_[c] * h * h * slope_n_[c];  // A = g_z h^2 |c^n| / 2
  }
  const CorrectionSolve solve = implicit_->solve(
      state_.h, a_, fixed_, w_x_.data(), w_y_.data(), dt, config_.earth_pressure.implicit_tolerance,
      kCorrectionMaxIterations, z_x_.data(), z_y_.data());
  require_converged(solve, "finite-volume solver", time_);
  pressure_iterations_ = solve.iterations;
#pragma omp parallel for schedule(static)
  for (long c = 0; c < n; ++c) {
    state_.hu[c] += state_.h[c] * z_x_[c];  // h u^{n+1} = h (u** + z)
    state_.hv[c] += state_.h[c] * z_y_[c];
  }
}

double FiniteVolumeSolver::stable_time_step() const {
  // dt = C / max over wet cells (lambda_x/dx + lambda_y/dy), k = k_max (section 5), capped by
  // the viscous limit of a smooth k(div) (shallow/time_step.hpp).
  const double k = earth_pressure_.k_max();
  const double slope = implicit_ ? 0.0 : earth_pressure_.max_divergence_slope();
  const double inverse_spacing2 = 1.0 / (dx_ * dx_) + (ny_ > 1 ? 1.0 / (dy_ * dy_) : 0.0);
  const int n = nx_ * ny_;
  double rate = 0, viscous_rate = 0;
#pragma omp parallel for schedule(static) reduction(max : rate, viscous_rate)
  for (int c = 0; c < n; ++c) {
    const double h = state_.h[c];
    if (!(h >= h_dry_) || h <= 0) continue;
    const double u = state_.hu[c] / h, v = state_.hv[c] / h;
    rate = std::max(rate, lambda_max(u, h, beta_, k, g_z_[c]) / dx_ +
                              lambda_max(v, h, beta_, k, g_z_[c]) / dy_);
    viscous_rate =
        std::max(viscous_rate, shallow::viscous_rate(g_z_[c], h, slope, inverse_spacing2));
  }
  return limited_time_step(config_.cfl, rate, viscous_rate);
}

// ---- output -------------------------------------------------------------------------------

double FiniteVolumeSolver::volume() const {
  return row_sum(ny_,
                 [&](int j) {
                   double s = 0;
                   for (int i = 0; i < nx_; ++i) s += state_.h[cell(i, j)];
                   return s;
                 }) *
         dx_ * dy_;
}

runtime::Diagnostics FiniteVolumeSolver::diagnostics() const {
  const std::vector<double>& h = state_.h;
  const auto speed2 = [&](int c) {
    return h[c] >= h_dry_ && h[c] > 0
               ? (state_.hu[c] * state_.hu[c] + state_.hv[c] * state_.hv[c]) / (h[c] * h[c])
               : 0.0;
  };
  const auto row = [&](auto term) {
    return row_sum(ny_, [&](int j) {
      double s = 0;
      for (int i = 0; i < nx_; ++i) s += term(i, j, cell(i, j));
      return s;
    });
  };
  const double sum_h = row([&](int, int, int c) { return h[c]; });
  const double sum_hx = row([&](int i, int, int c) { return h[c] * cell_x(i); });
  const double sum_hy = row([&](int, int j, int c) { return h[c] * cell_y(j); });
  const double sum_ke = row([&](int, int, int c) { return h[c] * speed2(c); });
  double max_depth = 0, max_speed2 = 0, front = x_min_;
  for (int j = 0; j < ny_; ++j) {
    for (int i = 0; i < nx_; ++i) {
      const int c = cell(i, j);
      max_depth = std::max(max_depth, h[c]);
      max_speed2 = std::max(max_speed2, speed2(c));
      if (h[c] > h_dry_) front = std::max(front, cell_x(i));
    }
  }
  const double area = dx_ * dy_;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  return {{"mass", sum_h * area},
          {"outflow", outflow_},
          {"centroid_x", sum_h > 0 ? sum_hx / sum_h : nan},
          {"centroid_y", sum_h > 0 ? sum_hy / sum_h : nan},
          {"max_depth", max_depth},
          {"max_speed", std::sqrt(max_speed2)},
          {"kinetic_energy", 0.5 * config_.density * sum_ke * area},
          {"pressure_iterations", static_cast<double>(pressure_iterations_)},
          {"front_x", front}};
}

io::Mesh FiniteVolumeSolver::mesh() const {
  io::Mesh m;
  m.centring = io::Centring::cell;
  m.field_shape = {ny_, nx_};
  m.nodes.reserve(static_cast<std::size_t>(nx_ + 1) * (ny_ + 1) * 3);
  for (int j = 0; j <= ny_; ++j) {
    for (int i = 0; i <= nx_; ++i) {
      const auto p = config_.surface->position(x_min_ + i * dx_, y_min_ + j * dy_);
      m.nodes.insert(m.nodes.end(), p.begin(), p.end());
    }
  }
  const auto corner = [&](int i, int j) { return static_cast<long>(j) * (nx_ + 1) + i; };
  for (int j = 0; j < ny_; ++j) {
    for (int i = 0; i < nx_; ++i) {
      m.quads.insert(m.quads.end(),
                     {corner(i, j), corner(i + 1, j), corner(i + 1, j + 1), corner(i, j + 1)});
      m.x.push_back(cell_x(i));
      m.y.push_back(cell_y(j));
    }
  }
  return m;
}

std::vector<runtime::Field> FiniteVolumeSolver::fields() const {
  const std::size_t n = state_.h.size();
  std::vector<double> u(n), v(n);
  for (std::size_t c = 0; c < n; ++c) {
    const double h = state_.h[c];
    const bool wet = h >= h_dry_ && h > 0;
    u[c] = wet ? state_.hu[c] / h : 0.0;
    v[c] = wet ? state_.hv[c] / h : 0.0;
  }
  return state_fields(state_.h, state_.hu, state_.hv, std::move(u), std::move(v));
}

bool FiniteVolumeSolver::state_is_finite() const {
  return shallow::state_is_finite(state_.h, state_.hu, state_.hv);
}

}  // namespace debris::shallow::fv
