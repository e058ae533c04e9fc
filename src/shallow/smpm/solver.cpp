// Spectral multidomain penalty method solver (physics/depth-integrated.md sections 1-4).
#include "debris/shallow/smpm/solver.hpp"

#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "debris/shallow/config_check.hpp"
#include "debris/shallow/equations.hpp"
#include "debris/shallow/friction.hpp"
#include "debris/shallow/output.hpp"
#include "debris/shallow/smpm/block.hpp"
#include "debris/shallow/smpm/filter.hpp"
#include "debris/shallow/smpm/interfacial_averaging.hpp"
#include "debris/shallow/smpm/limiter.hpp"
#include "debris/shallow/smpm/shock_filter.hpp"
#include "debris/shallow/smpm/velocity.hpp"
#include "debris/shallow/time_step.hpp"

namespace debris::shallow::smpm {
namespace {

[[noreturn]] void invalid(const std::string& what) { throw std::invalid_argument("SMPM: " + what); }

const Config& validated(const Config& c) {
  const SmpmConfig& s = c.smpm;
  if (s.order < 2 || s.order > 16) {
    invalid("order (polynomial degree N) must lie in 2..16, got " + std::to_string(s.order));
  }
  if (s.subdomains_x < 1 || s.subdomains_y < 1)
    invalid("subdomains_x and subdomains_y must be >= 1");
  if (!(s.filter_order >= 1)) invalid("filter_order must be >= 1");
  if (s.subcell.enabled && !(s.subcell.max_blend >= 0 && s.subcell.max_blend <= 1))
    invalid("subcell max_blend must lie in [0, 1]");
  if (!(s.filter_strength >= 0) || !std::isfinite(s.filter_strength)) {
    invalid("filter_strength must be finite and >= 0");
  }
  const ShockFilterConfig& sf = s.shock_filter;
  if (sf.enabled) {
    if (sf.order < 1) invalid("shock_filter order must be >= 1");
    if (!(sf.strength >= 0) || !std::isfinite(sf.strength))
      invalid("shock_filter strength must be finite and >= 0");
    if (!(sf.width > 0) || !std::isfinite(sf.width) || !std::isfinite(sf.threshold))
      invalid("shock_filter threshold must be finite and its width > 0");
  }
  check_common(c, "SMPM");
  return c;
}

std::vector<double> uniform_faces(double lo, double hi, int count) {
  std::vector<double> f(count + 1);
  for (int i = 0; i <= count; ++i) f[i] = lo + (hi - lo) * i / count;
  f.back() = hi;
  return f;
}

// A face node sees the geometry and the initial data of its own subdomain: sample a hair
// inside it, so that jumps placed on interfaces (kappa on the flume, a dam) are one-sided.
double inside(double x, int i, int n, double length) {
  const double hair =
      std::max(1e-13 * length, 8.0 * std::numeric_limits<double>::epsilon() * std::abs(x));
  return i == 0 ? x + hair : i == n ? x - hair : x;
}

// SSP-RK(4,3): q1 = q + dt/2 L, q2 = q1 + dt/2 L, q3 = 2/3 q + 1/3 (q2 + dt/2 L),
// q^{n+1} = q3 + dt/2 L (Kraaijevanger 1991; section 4.3).
constexpr std::array<std::pair<double, double>, 4> kRk43 = {
    {{0.0, 0.5}, {0.0, 0.5}, {2.0 / 3.0, 0.5}, {0.0, 0.5}}};
// SSP-RK3: q1 = q + dt L, q2 = 3/4 q + 1/4 (q1 + dt L), q^{n+1} = 1/3 q + 2/3 (q2 + dt L)
// (Shu & Osher 1988; section 4.3).
constexpr std::array<std::pair<double, double>, 3> kRk3 = {
    {{0.0, 1.0}, {0.75, 1.0}, {1.0 / 3.0, 1.0}}};

// Depth scale eps of the near-dry velocity desingularisation (node_velocity), in units of
// h_dry: eps = 30 h_dry = 3e-4 h_max(0) at the default h_dry = 1e-5 h_max(0). Measured: the
// spurious speeds reach up to ~3-10 h_dry (flume smoke run, 0.02 s: max_speed 16 m/s at
// eps = 0, 19.6 at 3 h_dry, 0.75 at 10 h_dry), so 30 h_dry leaves a factor 3; and it stays
// below the 1e-3 h0 front level, where u stays exactly hu/h (Ritter's tip).
// It is at least 3e-4 h_max(0) where a smaller h_dry is configured.
constexpr double kDesingularisationDepth = 30.0;
constexpr double kDesingularisationFraction = 3e-4;

}  // namespace

SpectralSolver::SpectralSolver(const Config& config)
    : config_(validated(config)),
      earth_pressure_(config.earth_pressure, config.internal_friction, config.bed_friction),
      basis_(lgl_basis(config.smpm.order)),
      order_(config.smpm.order),
      n1_(config.smpm.order + 1),
      n2_((config.smpm.order + 1) * (config.smpm.order + 1)),
      sub_x_(config.smpm.subdomains_x),
      sub_y_(config.smpm.subdomains_y),
      tan_delta_(std::tan(config.bed_friction)),
      h_dry_(config.dry_depth),
      eps_(kDesingularisationDepth * config.dry_depth),
      beta_(config.beta),
      needs_divergence_(config.earth_pressure.mode != EarthPressureMode::constant),
      constant_k_(config.earth_pressure.mode == EarthPressureMode::constant &&
                  !config.earth_pressure.hydrostatic_at_rest),
      k_const_(config.earth_pressure.constant_value) {
  d_ = basis_.differentiation;
  filt_ = filter_matrix(basis_, config_.smpm.filter_order, config_.smpm.filter_strength);
  filt_t_ = filt_.transpose();
  if (config_.smpm.shock_filter.enabled) {
    shock_filter_ = std::make_unique<ShockFilter>(basis_, config_.smpm.shock_filter);
  }
  if (config_.smpm.subcell.enabled) {
    subcell_ = std::make_unique<SubcellIndicator>(basis_, config_.dry_depth,
                                                  config_.smpm.subcell.max_blend);
    raw_blend_.assign(subdomain_count(), 0.0);
    sensor_.assign(subdomain_count(), 0.0);
  }
  weights2_.resize(n2_);
  for (int j = 0; j < n1_; ++j) {
    for (int i = 0; i < n1_; ++i) weights2_[j * n1_ + i] = basis_.weights[i] * basis_.weights[j];
  }
  const GridConfig& g = config_.grid;
  faces_x_ = uniform_faces(g.x_min, g.x_max, sub_x_);
  faces_y_ = uniform_faces(g.y_min, g.y_max, sub_y_);

  const std::size_t n = static_cast<std::size_t>(node_count());
  for (std::vector<double>* a : {&x_, &y_, &area_, &g_x_, &g_z_, &kappa_, &u_, &v_, &k_}) {
    a->assign(n, 0.0);
  }
  for (Conserved* q : {&state_, &stage_a_, &stage_b_, &rate_}) {
    q->h.assign(n, 0.0);
    q->hu.assign(n, 0.0);
    q->hv.assign(n, 0.0);
  }
  if (config_.smpm.interfacial_averaging) scratch_ = state_;
  outflow_rate_.assign(subdomain_count(), 0.0);
  negative_.assign(subdomain_count(), 0);
  shocked_.assign(subdomain_count(), 0);
  blended_.assign(subdomain_count(), 0);
  blend_.assign(subdomain_count(), 0.0);
  if (subcell_) face_flux_.assign(static_cast<std::size_t>(subdomain_count()) * 4 * n1_, Flux{});
  interface_flux_.resize(static_cast<std::size_t>((sub_x_ - 1) * sub_y_ + sub_x_ * (sub_y_ - 1)) *
                         n1_);

  const terrain::Surface& surface = *config_.surface;
  const double grav = config_.gravity;
  for (int e = 0; e < subdomain_count(); ++e) {
    const int ex = e % sub_x_, ey = e / sub_x_;
    const double x0 = faces_x_[ex], lx = faces_x_[ex + 1] - x0;
    const double y0 = faces_y_[ey], ly = faces_y_[ey + 1] - y0;
    for (int j = 0; j < n1_; ++j) {
      for (int i = 0; i < n1_; ++i) {
        const long c = index(e, i, j);
        // x = x_a + (xi + 1) L_x / 2 (section 4.1)
        x_[c] = i == order_ ? x0 + lx : x0 + (basis_.nodes[i] + 1.0) * 0.5 * lx;
        y_[c] = j == order_ ? y0 + ly : y0 + (basis_.nodes[j] + 1.0) * 0.5 * ly;
        area_[c] = weights2_[j * n1_ + i] * 0.25 * lx * ly;
        const double xs = inside(x_[c], i, order_, lx), ys = inside(y_[c], j, order_, ly);
        if (surface.elevation(xs, ys) != 0.0) {
          invalid("terrain rasters are not supported; use the finite-volume solver");
        }
        const double zeta = surface.inclination(xs, ys);
        g_x_[c] = grav * std::sin(zeta);  // g_x = g sin(zeta) (section 1)
        g_z_[c] = grav * std::cos(zeta);  // g_z = g cos(zeta) (section 1)
        kappa_[c] = config_.curvature ? surface.curvature(xs, ys) : 0.0;
        const double h = config_.initial_depth(xs, ys);
        if (!(h >= 0) || !std::isfinite(h)) invalid("initial depth must be finite and >= 0");
        state_.h[c] = h;
      }
    }
  }
  const double h_max0 = *std::max_element(state_.h.begin(), state_.h.end());
  eps_ = std::max(eps_, kDesingularisationFraction * h_max0);

  if (config_.earth_pressure.mode == EarthPressureMode::regularised &&
      config_.earth_pressure.implicit) {
    implicit_ = std::make_unique<ImplicitPressure>(
        OperatorGrid{&basis_, sub_x_, sub_y_, faces_x_, faces_y_, config_.boundaries, &area_});
    for (std::vector<double>* a :
         {&u_n_, &v_n_, &div_n_, &k_frozen_, &slope_n_, &a_, &w_x_, &w_y_, &z_x_, &z_y_}) {
      a->assign(n, 0.0);
    }
    fixed_.assign(n, 0);
  }
}

std::string SpectralSolver::summary() const {
  return "shallow/smpm N = " + std::to_string(order_) + ", " + std::to_string(sub_x_) + " x " +
         std::to_string(sub_y_) + " subdomains (" + std::to_string(node_count()) + " nodes)";
}

void SpectralSolver::set_state(const std::vector<double>& h, const std::vector<double>& hu,
                               const std::vector<double>& hv) {
  const std::size_t n = state_.h.size();
  if (h.size() != n || hu.size() != n || hv.size() != n) invalid("set_state: size mismatch");
  state_.h = h;
  state_.hu = hu;
  state_.hv = hv;
}

void SpectralSolver::save_state(io::CheckpointWriter& out) const {
  shallow::save_state(out, state_.h, state_.hu, state_.hv, time_, steps_, outflow_);
  out.put("smpm/negative_means", negative_means_);
  out.put("smpm/shock_filtered", shocked_count_);
  out.put("smpm/subcell_blended", blended_count_);
  out.put("smpm/blending_factors", blend_);  // they set the velocities of the next dt
}

void SpectralSolver::load_state(const io::CheckpointReader& in) {
  shallow::load_state(in, {state_.h, state_.hu, state_.hv, time_, steps_, outflow_});
  in.get("smpm/negative_means", negative_means_);
  in.get("smpm/shock_filtered", shocked_count_);
  in.get("smpm/subcell_blended", blended_count_);
  in.get("smpm/blending_factors", blend_);
}

// ---- geometry of the faces -----------------------------------------------------------------

SpectralSolver::FaceInfo SpectralSolver::face(int e, int f) const {
  const int ex = e % sub_x_, ey = e / sub_x_;
  const Boundaries& bc = config_.boundaries;
  switch (f) {
    case 0:  // west, i = 0
      return {Axis::x, -1.0, ex > 0 ? e - 1 : -1, bc.x_min};
    case 1:  // east, i = N
      return {Axis::x, 1.0, ex < sub_x_ - 1 ? e + 1 : -1, bc.x_max};
    case 2:  // south, j = 0
      return {Axis::y, -1.0, ey > 0 ? e - sub_x_ : -1, bc.y_min};
    default:  // north, j = N
      return {Axis::y, 1.0, ey < sub_y_ - 1 ? e + sub_x_ : -1, bc.y_max};
  }
}

long SpectralSolver::face_node(int e, int f, int t) const {
  switch (f) {
    case 0:
      return index(e, 0, t);
    case 1:
      return index(e, order_, t);
    case 2:
      return index(e, t, 0);
    default:
      return index(e, t, order_);
  }
}

// ---- right-hand side ------------------------------------------------------------------------

template <int N1>
void SpectralSolver::volume_terms(Conserved& q, int e) {
  using B = Block<N1>;
  const int n = N1 == Eigen::Dynamic ? n1_ : N1;  // compile-time trip counts for the fixed sizes
  const long base = index(e, 0, 0);
  const int ex = e % sub_x_, ey = e / sub_x_;
  const double sx = 2.0 / (faces_x_[ex + 1] - faces_x_[ex]);  // d/dx = (2/L_x) d/dxi
  const double sy = 2.0 / (faces_y_[ey + 1] - faces_y_[ey]);
  const typename B::ConstMap d(d_.data(), n, n);
  const typename B::ConstMap h(q.h.data() + base, n, n), g_x(g_x_.data() + base, n, n),
      g_z(g_z_.data() + base, n, n);
  typename B::Map hu(q.hu.data() + base, n, n), hv(q.hv.data() + base, n, n);
  typename B::Map u(u_.data() + base, n, n), v(v_.data() + base, n, n), k(k_.data() + base, n, n);
  typename B::Map rate_h(rate_.h.data() + base, n, n), rate_hu(rate_.hu.data() + base, n, n),
      rate_hv(rate_.hv.data() + base, n, n);
  typename B::Mat f_h(n, n), g_h(n, n), f_hu(n, n), f_hv(n, n), g_hu(n, n), g_hv(n, n);
  typename B::Mat dx_fh(n, n), dy_gh(n, n), dx_h(n, n), dy_h(n, n);
  const int count = n * n;
  const double eps = desingularisation_depth(e);

  // Velocities, 0 where dry (h < h_dry; section 4.4), desingularised below eps with the
  // momentum reset to h u, h v there (mass untouched); mass fluxes F_h = h u, G_h = h v.
  for (int c = 0; c < count; ++c) {
    const double hc = h(c);
    u(c) = node_velocity(hc, hu(c), h_dry_, eps);
    v(c) = node_velocity(hc, hv(c), h_dry_, eps);
    if (!(hc >= eps)) {
      hu(c) = hc * u(c);
      hv(c) = hc * v(c);
    }
    f_h(c) = hc * u(c);
    g_h(c) = hc * v(c);
  }
  // ((D (x) I) F)_ij = sum_m D_im F_mj, ((I (x) D) G)_ij = sum_m D_jm G_im (section 4.1).
  derivative_x(d, f_h, dx_fh);
  derivative_y(d, g_h, dy_gh);

  // Earth pressure per node from div = (d_x(hu) - u d_x h)/h + (d_y(hv) - v d_y h)/h (section 2).
  const bool frozen = freeze_k_;
  if (needs_divergence_ && !frozen) {
    derivative_x(d, h, dx_h);
    derivative_y(d, h, dy_h);
  }
  for (int c = 0; c < count; ++c) {
    const double hc = h(c);
    if (!(hc >= h_dry_ && hc > 0)) {
      k(c) = EarthPressure::dry_value;  // dry nodes take k = 1 (section 2)
    } else if (constant_k_) {
      k(c) = k_const_;
    } else if (frozen) {
      k(c) = k_frozen_[base + c];  // k^n of the step's start (implicit k(div))
    } else {
      const double div =
          needs_divergence_
              ? (sx * (dx_fh(c) - u(c) * dx_h(c)) + sy * (dy_gh(c) - v(c) * dy_h(c))) / hc
              : 0.0;
      k(c) = earth_pressure_.coefficient(div, std::sqrt(u(c) * u(c) + v(c) * v(c)));
    }
    // F and G at the node with its own k (section 4.1).
    const Flux f = flux_x(hc, u(c), v(c), beta_, k(c), g_z(c));
    const Flux g = flux_y(hc, u(c), v(c), beta_, k(c), g_z(c));
    f_hu(c) = f.hu;
    f_hv(c) = f.hv;
    g_hu(c) = g.hu;
    g_hv(c) = g.hv;
  }

  // dQ/dt = -(2/L_x) (D (x) I) F - (2/L_y) (I (x) D) G + S, S = g_x h (section 4.1).
  rate_h = -sx * dx_fh - sy * dy_gh;
  derivative_x(d, f_hu, rate_hu);
  derivative_y(d, g_hu, dy_gh);
  rate_hu = -sx * rate_hu - sy * dy_gh;
  rate_hu.array() += g_x.array() * h.array();
  derivative_x(d, f_hv, rate_hv);
  derivative_y(d, g_hv, dy_gh);
  rate_hv = -sx * rate_hv - sy * dy_gh;
}

void SpectralSolver::volume_pass(Conserved& q) {
  const int subdomains = subdomain_count();
  if (n1_ == 9) {
#pragma omp for schedule(static)
    for (int e = 0; e < subdomains; ++e) volume_terms<9>(q, e);
  } else {
#pragma omp for schedule(static)
    for (int e = 0; e < subdomains; ++e) volume_terms<Eigen::Dynamic>(q, e);
  }
}

long SpectralSolver::interface_index(int e, int f) const {
  const int ex = e % sub_x_, ey = e / sub_x_;
  switch (f) {
    case 0:  // west: the x-face between ex - 1 and ex
      return static_cast<long>(ey) * (sub_x_ - 1) + ex - 1;
    case 1:
      return static_cast<long>(ey) * (sub_x_ - 1) + ex;
    case 2:  // south: the y-face between ey - 1 and ey, after all x-faces
      return static_cast<long>(sub_x_ - 1) * sub_y_ + static_cast<long>(ey - 1) * sub_x_ + ex;
    default:
      return static_cast<long>(sub_x_ - 1) * sub_y_ + static_cast<long>(ey) * sub_x_ + ex;
  }
}

void SpectralSolver::interface_pass(const Conserved& q) {
  // Every interior face once, seen from its lower subdomain (the east and north faces); the
  // upper one takes -F*_n, which is the Rusanov flux with in and out swapped, bit for bit.
  const int subdomains = subdomain_count();
#pragma omp for schedule(static)
  for (int e = 0; e < subdomains; ++e) {
    for (int f = 1; f < 4; f += 2) {
      const FaceInfo fi = face(e, f);
      if (fi.neighbour < 0) continue;
      const long own0 = face_node(e, f, 0), other0 = face_node(fi.neighbour, f ^ 1, 0);
      const long stride = fi.axis == Axis::x ? n1_ : 1;
      InterfaceFlux* out = &interface_flux_[static_cast<std::size_t>(interface_index(e, f)) * n1_];
      for (int t = 0; t < n1_; ++t) {
        const NodeState lower = node_state(q, own0 + t * stride);
        const NodeState upper = node_state(q, other0 + t * stride);
        out[t].lower = axis_flux(lower, fi.axis, beta_);
        out[t].upper = axis_flux(upper, fi.axis, beta_);
        out[t].numerical =
            rusanov_flux(lower, out[t].lower, upper, out[t].upper, 1.0, fi.axis, beta_);
      }
    }
  }
}

void SpectralSolver::face_penalties(const Conserved& q, int e) {
  const int ex = e % sub_x_, ey = e / sub_x_;
  const double lx = faces_x_[ex + 1] - faces_x_[ex], ly = faces_y_[ey + 1] - faces_y_[ey];
  const double w0 = basis_.weights[0];
  double outflow = 0;
  for (int f = 0; f < 4; ++f) {
    const FaceInfo fi = face(e, f);
    const bool along_x = fi.axis == Axis::x;
    const double tau = (2.0 / (along_x ? lx : ly)) / w0;  // tau = (2/L)/w_0 (section 4.2)
    const double half_tangential = 0.5 * (along_x ? ly : lx);
    const bool outflow_face = fi.neighbour < 0 && fi.boundary == BoundaryType::outflow;
    const long own0 = face_node(e, f, 0), stride = along_x ? n1_ : 1;
    const InterfaceFlux* shared =
        fi.neighbour >= 0 ? &interface_flux_[static_cast<std::size_t>(interface_index(e, f)) * n1_]
                          : nullptr;
    const bool lower = fi.normal > 0;  // e is the face's lower subdomain
    for (int t = 0; t < n1_; ++t) {
      const long own = own0 + t * stride;
      Flux numerical, f_in;
      if (shared) {
        const InterfaceFlux& s = shared[t];
        f_in = lower ? s.lower : s.upper;
        numerical = lower ? s.numerical : Flux{-s.numerical.h, -s.numerical.hu, -s.numerical.hv};
      } else {
        const NodeState in = node_state(q, own);
        f_in = axis_flux(in, fi.axis, beta_);
        numerical = boundary_flux(in, f_in, fi.boundary, fi.normal, fi.axis, beta_);
      }
      if (subcell_) face_flux_[(static_cast<std::size_t>(e) * 4 + f) * n1_ + t] = numerical;
      const Flux p = face_penalty(numerical, f_in, fi.normal, tau);
      rate_.h[own] += p.h;
      rate_.hu[own] += p.hu;
      rate_.hv[own] += p.hv;
      // Outflow volume rate: numerical mass flux with the GLL face weights (section 4.2).
      if (outflow_face) outflow += basis_.weights[t] * half_tangential * numerical.h;
    }
  }
  outflow_rate_[e] = outflow;
}

void SpectralSolver::blending_pass(const Conserved& q) {
  const int subdomains = subdomain_count();
#pragma omp for schedule(static)
  for (int e = 0; e < subdomains; ++e) {
    raw_blend_[e] = subcell_->blending_factor(&q.h[index(e, 0, 0)], sensor_[e]);
  }
  // alpha = max(alpha, alpha_neighbour / 2) over the face neighbours (Hennemann et al. 2021,
  // section 4.1): the blend does not switch off abruptly next to a troubled subdomain.
#pragma omp for schedule(static)
  for (int e = 0; e < subdomains; ++e) {
    double alpha = raw_blend_[e];
    for (int f = 0; f < 4; ++f) {
      const int neighbour = face(e, f).neighbour;
      if (neighbour >= 0) alpha = std::max(alpha, 0.5 * raw_blend_[neighbour]);
    }
    blend_[e] = alpha;
  }
}

void SpectralSolver::blend_subcells(const Conserved& q, int e, double delta_t) {
  const long base = index(e, 0, 0);
  double alpha = blend_[e];
  // The forward-Euler sub-step q + Delta L_SMPM leaves some depth negative: blend at least as
  // far towards L_FV as keeps every node >= 0 (after Rueda-Ramirez & Gassner 2021, "A subcell
  // finite volume positivity-preserving limiter for DGSEM discretizations of the Euler
  // equations", section 3); Delta = 0 asks for the a-priori alpha only.
  bool negative = false;
  for (long c = base; c < base + n2_ && delta_t > 0; ++c) {
    negative = negative || q.h[c] + delta_t * rate_.h[c] < 0;
  }
  if (!(alpha > 0) && !negative) return;
  const int ex = e % sub_x_, ey = e / sub_x_;
  const double sx = 2.0 / (faces_x_[ex + 1] - faces_x_[ex]);
  const double sy = 2.0 / (faces_y_[ey + 1] - faces_y_[ey]);
  std::array<double, 17 * 17> fv_h, fv_hu, fv_hv;
  const SubdomainNodes nodes{n1_,       &q.h[base], &q.hu[base], &q.hv[base], &u_[base],
                             &v_[base], &k_[base],  &g_z_[base], &g_x_[base]};
  subcell_rates(nodes, basis_, sx, sy, beta_, h_dry_,
                &face_flux_[static_cast<std::size_t>(e) * 4 * n1_], fv_h.data(), fv_hu.data(),
                fv_hv.data());
  if (negative) {
    for (int c = 0; c < n2_; ++c) {
      // h(alpha) = h_SMPM + alpha (h_FV - h_SMPM) >= 0 where h_SMPM < 0 <= h_FV.
      const double h_smpm = q.h[base + c] + delta_t * rate_.h[base + c];
      const double h_fv = q.h[base + c] + delta_t * fv_h[c];
      if (h_smpm < 0 && h_fv > h_smpm) alpha = std::max(alpha, -h_smpm / (h_fv - h_smpm));
    }
    alpha = std::min(alpha, 1.0);
  }
  blend_[e] = alpha;
  if (delta_t > 0) blended_[e] = 1;  // a step's flag (skips the filter); not from evaluate_rhs
  // dQ/dt = (1 - alpha) L_SMPM + alpha L_FV (Hennemann et al. 2021, section 3).
  for (int c = 0; c < n2_; ++c) {
    rate_.h[base + c] = (1.0 - alpha) * rate_.h[base + c] + alpha * fv_h[c];
    rate_.hu[base + c] = (1.0 - alpha) * rate_.hu[base + c] + alpha * fv_hu[c];
    rate_.hv[base + c] = (1.0 - alpha) * rate_.hv[base + c] + alpha * fv_hv[c];
  }
}

void SpectralSolver::rhs_pass(Conserved& q) {
  // Inside a parallel region: the blending factors (subcell only; the velocities of a subdomain
  // blended wholly depend on them), then the volume terms; the caller follows with the face
  // penalties and the blend per subdomain.
  if (subcell_) blending_pass(q);
  volume_pass(q);
}

void SpectralSolver::evaluate_rhs() {
  const int subdomains = subdomain_count();
#pragma omp parallel
  {
    rhs_pass(state_);
    interface_pass(state_);
#pragma omp for schedule(static)
    for (int e = 0; e < subdomains; ++e) {
      face_penalties(state_, e);
      if (subcell_) blend_subcells(state_, e, 0.0);
    }
  }
}

// ---- sub-step pieces ------------------------------------------------------------------------

void SpectralSolver::limit_subdomain(Conserved& q, int e) {
  const long base = index(e, 0, 0);
  const LimiterOutcome outcome =
      limit_positivity(q.h.data() + base, q.hu.data() + base, q.hv.data() + base, weights2_.data(),
                       n2_, 1e-12 * h_dry_);
  if (outcome == LimiterOutcome::negative_mean) negative_[e] = 1;
}

void SpectralSolver::friction_subdomain(const Conserved& start, Conserved& q, int e,
                                        double delta_t) {
  // Pi = Delta tan(delta) N_b(q_s) from the sub-step's start; m = 0 where h < h_dry, else the
  // limited Coulomb update (section 3).
  const long base = index(e, 0, 0);
  for (long c = base; c < base + n2_; ++c) {
    const double impulse = friction_impulse(
        delta_t, tan_delta_, basal_normal_stress(start.h[c], u_[c], g_z_[c], kappa_[c]));
    const Momentum m = coulomb_limited(q.h[c], {q.hu[c], q.hv[c]}, impulse, h_dry_);
    q.hu[c] = m.hu;
    q.hv[c] = m.hv;
  }
}

void SpectralSolver::euler_update(const Conserved& from, Conserved& to, int e, Stage stage,
                                  double dt) {
  const long base = index(e, 0, 0);
  const double delta_t = stage.c * dt;
  // q* = q_s + Delta L(q_s) (section 3).
  for (long c = base; c < base + n2_; ++c) {
    to.h[c] = from.h[c] + delta_t * rate_.h[c];
    to.hu[c] = from.hu[c] + delta_t * rate_.hu[c];
    to.hv[c] = from.hv[c] + delta_t * rate_.hv[c];
  }
  // -> positivity limiter -> momentum 0 where dry -> friction (section 4.4).
  limit_subdomain(to, e);
  friction_subdomain(from, to, e, delta_t);
  if (stage.a == 0) return;
  // -> SSP convex combination with q^n.
  const double b = 1.0 - stage.a;
  for (long c = base; c < base + n2_; ++c) {
    to.h[c] = stage.a * state_.h[c] + b * to.h[c];
    to.hu[c] = stage.a * state_.hu[c] + b * to.hu[c];
    to.hv[c] = stage.a * state_.hv[c] + b * to.hv[c];
  }
}

double SpectralSolver::sum_outflow_rates() const {
  double rate = 0;
  for (double r : outflow_rate_) rate += r;  // in subdomain order: thread-count independent
  return rate;
}

double SpectralSolver::euler_substep(Conserved& from, Conserved& to, Stage stage, double dt) {
  const int subdomains = subdomain_count();
#pragma omp parallel
  {
    rhs_pass(from);
    interface_pass(from);
    // Each subdomain gathers its faces' fluxes: no scatter, no race.
#pragma omp for schedule(static)
    for (int e = 0; e < subdomains; ++e) {
      face_penalties(from, e);
      if (subcell_) blend_subcells(from, e, stage.c * dt);
      euler_update(from, to, e, stage, dt);
    }
  }
  return sum_outflow_rates();
}

void SpectralSolver::filter_subdomain(Conserved& q, int e) {
  const long base = index(e, 0, 0);
  for (std::vector<double>* a : {&q.h, &q.hu, &q.hv}) {
    if (n1_ == 9) {
      filter_block<9>(filt_.data(), filt_t_.data(), n1_, a->data() + base);
    } else {
      filter_block<Eigen::Dynamic>(filt_.data(), filt_t_.data(), n1_, a->data() + base);
    }
  }
}

void SpectralSolver::shock_filter_subdomain(Conserved& q, int e) {
  const long base = index(e, 0, 0);
  shocked_[e] = shock_filter_->apply(q.h.data() + base, q.hu.data() + base, q.hv.data() + base) > 0;
}

void SpectralSolver::dry_threshold(Conserved& q, int e) {
  const long base = index(e, 0, 0);
  for (long c = base; c < base + n2_; ++c) {
    if (!(q.h[c] >= h_dry_)) q.hu[c] = q.hv[c] = 0.0;  // section 4.4
  }
}

void SpectralSolver::end_of_step() {
  // filter -> [shock filter] -> [interfacial averaging] -> positivity limiter -> dry threshold
  // (section 4.4).
  const int subdomains = subdomain_count();
  const bool shock = shock_filter_ != nullptr;
  const bool averaging = config_.smpm.interfacial_averaging;
#pragma omp parallel
  {
#pragma omp for schedule(static)
    for (int e = 0; e < subdomains; ++e) {
      // A blended subdomain has the finite-volume part's dissipation; filtering its
      // positivity-preserving state again would bring back the negative depths that the
      // limiter then contracts towards the mean (measured on Ritter: L1 0.0035 instead of 0.0026).
      if (!blended_[e]) filter_subdomain(state_, e);
      if (shock) shock_filter_subdomain(state_, e);
    }
    if (averaging) {
      const InterfaceGrid grid{order_, sub_x_, sub_y_, h_dry_};
#pragma omp for schedule(static)
      for (int e = 0; e < subdomains; ++e) {
        copy_subdomain(grid, state_.h.data(), scratch_.h.data(), e);
        copy_subdomain(grid, state_.hu.data(), scratch_.hu.data(), e);
        copy_subdomain(grid, state_.hv.data(), scratch_.hv.data(), e);
      }
#pragma omp for schedule(static)
      for (int e = 0; e < subdomains; ++e) {
        average_interfaces(grid, {scratch_.h.data(), scratch_.hu.data(), scratch_.hv.data()},
                           {state_.h.data(), state_.hu.data(), state_.hv.data()}, e);
      }
    }
#pragma omp for schedule(static)
    for (int e = 0; e < subdomains; ++e) {
      limit_subdomain(state_, e);
      dry_threshold(state_, e);
    }
  }
}

void SpectralSolver::sensor_pass() {
  const int subdomains = subdomain_count();
#pragma omp parallel for schedule(static)
  for (int e = 0; e < subdomains; ++e) sensor_[e] = subcell_->sensor(&state_.h[index(e, 0, 0)]);
}

void SpectralSolver::advance(double dt) {
  if (subcell_) sensor_pass();  // the modal sensor of q^n for every sub-step of this step
  if (implicit_) freeze_earth_pressure();
  // q_out = a q^n + (1 - a) (q_s + c dt L(q_s)) per stage, ping-ponging between two buffers;
  // the outflow volume follows the same combinations, so mass + outflow is conserved.
  const auto run = [&](const auto& stages) {
    Conserved* from = &state_;
    Conserved* buffers[2] = {&stage_a_, &stage_b_};
    double outflow = outflow_;
    std::size_t s = 0;
    for (const auto& [a, c] : stages) {
      Conserved* to = buffers[s++ % 2];
      const double rate = euler_substep(*from, *to, {a, c}, dt);
      outflow = a * outflow_ + (1.0 - a) * (outflow + c * dt * rate);
      from = to;
    }
    std::swap(state_, *buffers[(s - 1) % 2]);
    outflow_ = outflow;
  };
  if (config_.smpm.integrator == TimeIntegrator::ssp_rk43) {
    run(kRk43);
  } else {
    run(kRk3);
  }
  if (implicit_) correct_earth_pressure(dt);
  end_of_step();
  for (unsigned char& flag : negative_) {
    negative_means_ += flag;
    flag = 0;
  }
  shocked_count_ = 0;
  for (unsigned char flag : shocked_) shocked_count_ += flag;
  blended_count_ = 0;
  for (unsigned char& flag : blended_) {
    blended_count_ += flag;
    flag = 0;
  }
  time_ += dt;
  ++steps_;
}

void SpectralSolver::freeze_earth_pressure() {
  const long n = node_count();
#pragma omp parallel for schedule(static)
  for (long c = 0; c < n; ++c) {
    const double eps = desingularisation_depth(static_cast<int>(c / n2_));
    u_n_[c] = node_velocity(state_.h[c], state_.hu[c], h_dry_, eps);
    v_n_[c] = node_velocity(state_.h[c], state_.hv[c], h_dry_, eps);
  }
  central_divergence(implicit_->grid(), u_n_.data(), v_n_.data(), div_n_.data());
#pragma omp parallel for schedule(static)
  for (long c = 0; c < n; ++c) {
    const double h = state_.h[c];
    const double div = div_n_[c];
    const double speed = std::sqrt(u_n_[c] * u_n_[c] + v_n_[c] * v_n_[c]);
    if (!(h >= h_dry_ && h > 0)) {
      k_frozen_[c] = EarthPressure::dry_value;  // dry nodes take k = 1 (section 2)
      slope_n_[c] = 0.0;
      continue;
    }
    // The stages take k(div^n) - c^n div^n with the chord c^n = (k(div^n) - k(0)) / div^n,
    // i.e. k(0) = k_mid (1 at nodes held at rest); the correction adds c^n div^{n+1}
    // (implicit_pressure.hpp).
    slope_n_[c] = -earth_pressure_.chord_slope(div, speed);
    k_frozen_[c] = earth_pressure_.coefficient(div, speed) + slope_n_[c] * div;
  }
  freeze_k_ = true;
}

void SpectralSolver::correct_earth_pressure(double dt) {
  freeze_k_ = false;
  const long n = node_count();
#pragma omp parallel for schedule(static)
  for (long c = 0; c < n; ++c) {
    const double h = state_.h[c];
    const double eps = desingularisation_depth(static_cast<int>(c / n2_));
    // Near-dry nodes keep their explicit velocity: h u there is reset to h u(h) anyway.
    fixed_[c] = !(h >= eps);
    w_x_[c] = node_velocity(h, state_.hu[c], h_dry_, eps);
    w_y_[c] = node_velocity(h, state_.hv[c], h_dry_, eps);
    a_[c] = fixed_[c] ? 0.0 : 0.5 * g_z_[c] * h * h * slope_n_[c];  // A = g_z h^2 |c^n| / 2
  }
  // h u^{n+1} - dt Grad(A Div u^{n+1}) = h u**: z = u^{n+1} - u** (implicit_pressure.hpp).
  const CorrectionSolve solve = implicit_->solve(
      state_.h, a_, fixed_, w_x_.data(), w_y_.data(), dt, config_.earth_pressure.implicit_tolerance,
      kCorrectionMaxIterations, z_x_.data(), z_y_.data());
  require_converged(solve, "SMPM", time_);
  pressure_iterations_ = solve.iterations;
  // The stages' friction acted on velocities without this correction: first-order splitting,
  // whose error dominates the k(div) part's on the coarse flume's release (centroid shift at
  // 0.1 s 15 % larger at C = 0.45 than at C = 0.05; 2 % without friction). Moving the friction
  // after the correction instead lets the stages move mass with unbalanced velocities (rest
  // states no longer exact; 33 m/s nodes on the coarse flume).
#pragma omp parallel for schedule(static)
  for (long c = 0; c < n; ++c) {
    state_.hu[c] += state_.h[c] * z_x_[c];  // h u^{n+1} = h (u** + z)
    state_.hv[c] += state_.h[c] * z_y_[c];
  }
}

void SpectralSolver::filter_state() {
  const int subdomains = subdomain_count();
#pragma omp parallel for schedule(static)
  for (int e = 0; e < subdomains; ++e) filter_subdomain(state_, e);
}

void SpectralSolver::limit_state() {
  const int subdomains = subdomain_count();
#pragma omp parallel for schedule(static)
  for (int e = 0; e < subdomains; ++e) limit_subdomain(state_, e);
}

void SpectralSolver::friction_update(double dt) {
  const int subdomains = subdomain_count();
#pragma omp parallel for schedule(static)
  for (int e = 0; e < subdomains; ++e) friction_subdomain(state_, state_, e, dt);
}

double SpectralSolver::stable_time_step() const {
  // dt = C / max over wet nodes (lambda_x/dx_min,e + lambda_y/dy_min,e), k = k_max,
  // dx_min,e = (xi_1 - xi_0) L_x,e / 2 (section 4.3). A k(div) varying smoothly with div adds
  // the viscosity nu = g_z h |dk/d div| / 2 (see FiniteVolumeSolver::stable_time_step); its
  // explicit limit dt <= 1 / (2 nu (1/dx_min^2 + 1/dy_min^2)) is applied on the LGL spacing.
  const double k = earth_pressure_.k_max();
  const double slope = implicit_ ? 0.0 : earth_pressure_.max_divergence_slope();
  const int subdomains = subdomain_count();
  double rate = 0, viscous_rate = 0;
#pragma omp parallel for schedule(static) reduction(max : rate, viscous_rate)
  for (int e = 0; e < subdomains; ++e) {
    const int ex = e % sub_x_, ey = e / sub_x_;
    const double dx = basis_.min_spacing() * 0.5 * (faces_x_[ex + 1] - faces_x_[ex]);
    const double dy = basis_.min_spacing() * 0.5 * (faces_y_[ey + 1] - faces_y_[ey]);
    const double inverse_spacing2 = 1.0 / (dx * dx) + 1.0 / (dy * dy);
    const long base = index(e, 0, 0);
    const double eps = desingularisation_depth(e);
    for (long c = base; c < base + n2_; ++c) {
      const double h = state_.h[c];
      if (!(h >= h_dry_) || h <= 0) continue;
      const double u = node_velocity(h, state_.hu[c], h_dry_, eps);
      const double v = node_velocity(h, state_.hv[c], h_dry_, eps);
      rate = std::max(rate, lambda_max(u, h, beta_, k, g_z_[c]) / dx +
                                lambda_max(v, h, beta_, k, g_z_[c]) / dy);
      viscous_rate =
          std::max(viscous_rate, shallow::viscous_rate(g_z_[c], h, slope, inverse_spacing2));
    }
  }
  return limited_time_step(config_.cfl, rate, viscous_rate);
}

// ---- output ---------------------------------------------------------------------------------

template <typename Term>
double SpectralSolver::node_sum(Term term) const {
  const int subdomains = subdomain_count();
  std::vector<double> partial(static_cast<std::size_t>(subdomains));
#pragma omp parallel for schedule(static)
  for (int e = 0; e < subdomains; ++e) {
    double s = 0;
    const long base = index(e, 0, 0);
    for (long c = base; c < base + n2_; ++c) s += term(c);
    partial[e] = s;
  }
  double total = 0;
  for (double p : partial) total += p;  // subdomain order: thread-count independent
  return total;
}

double SpectralSolver::volume() const {
  // V = sum_e sum_ij w_i w_j (L_x,e/2)(L_y,e/2) h_ij (section 4.4).
  return node_sum([&](long c) { return area_[c] * state_.h[c]; });
}

runtime::Diagnostics SpectralSolver::diagnostics() const {
  const std::vector<double>& h = state_.h;
  const auto speed2 = [&](long c) {
    const double eps = desingularisation_depth(static_cast<int>(c / n2_));
    const double u = node_velocity(h[c], state_.hu[c], h_dry_, eps);
    const double v = node_velocity(h[c], state_.hv[c], h_dry_, eps);
    return u * u + v * v;
  };
  const double volume = node_sum([&](long c) { return area_[c] * h[c]; });
  const double sum_hx = node_sum([&](long c) { return area_[c] * h[c] * x_[c]; });
  const double sum_hy = node_sum([&](long c) { return area_[c] * h[c] * y_[c]; });
  const double sum_ke = node_sum([&](long c) { return area_[c] * h[c] * speed2(c); });
  double max_depth = 0, max_speed2 = 0, front = config_.grid.x_min;
  for (long c = 0; c < node_count(); ++c) {
    max_depth = std::max(max_depth, h[c]);
    max_speed2 = std::max(max_speed2, speed2(c));
    if (h[c] > h_dry_) front = std::max(front, x_[c]);
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  return {{"mass", volume},
          {"outflow", outflow_},
          {"centroid_x", volume > 0 ? sum_hx / volume : nan},
          {"centroid_y", volume > 0 ? sum_hy / volume : nan},
          {"max_depth", max_depth},
          {"max_speed", std::sqrt(max_speed2)},
          {"kinetic_energy", 0.5 * config_.density * sum_ke},
          {"shock_filtered", static_cast<double>(shocked_count_)},
          {"subcell_blended", static_cast<double>(blended_count_)},
          {"pressure_iterations", static_cast<double>(pressure_iterations_)},
          {"front_x", front}};
}

io::Mesh SpectralSolver::mesh() const {
  io::Mesh m;
  m.centring = io::Centring::node;
  m.field_shape = {subdomain_count(), n1_, n1_};
  const long n = node_count();
  m.nodes.reserve(static_cast<std::size_t>(n) * 3);
  for (long c = 0; c < n; ++c) {
    const auto p = config_.surface->position(x_[c], y_[c]);
    m.nodes.insert(m.nodes.end(), p.begin(), p.end());
  }
  // N x N quadrilaterals per subdomain on its own (duplicated) LGL nodes; node = value index.
  m.quads.reserve(static_cast<std::size_t>(subdomain_count()) * order_ * order_ * 4);
  for (int e = 0; e < subdomain_count(); ++e) {
    for (int j = 0; j < order_; ++j) {
      for (int i = 0; i < order_; ++i) {
        m.quads.insert(m.quads.end(), {index(e, i, j), index(e, i + 1, j), index(e, i + 1, j + 1),
                                       index(e, i, j + 1)});
      }
    }
  }
  m.x = x_;
  m.y = y_;
  return m;
}

std::vector<runtime::Field> SpectralSolver::fields() const {
  const std::size_t n = state_.h.size();
  std::vector<double> u(n), v(n);
  for (std::size_t c = 0; c < n; ++c) {
    const double eps = desingularisation_depth(static_cast<int>(c / n2_));
    u[c] = node_velocity(state_.h[c], state_.hu[c], h_dry_, eps);
    v[c] = node_velocity(state_.h[c], state_.hv[c], h_dry_, eps);
  }
  return state_fields(state_.h, state_.hu, state_.hv, std::move(u), std::move(v));
}

bool SpectralSolver::state_is_finite() const {
  return shallow::state_is_finite(state_.h, state_.hu, state_.hv);
}

}  // namespace debris::shallow::smpm
