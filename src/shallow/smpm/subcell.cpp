// Subcell finite-volume blending of the SMPM (see the header).
#include "debris/shallow/smpm/subcell.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "debris/shallow/fv/hllc.hpp"
#include "debris/shallow/smpm/filter.hpp"
#include "debris/shallow/smpm/penalty.hpp"
#include "debris/shallow/smpm/shock_filter.hpp"

namespace debris::shallow::smpm {

namespace {

double minmod(double a, double b) { return a * b <= 0 ? 0.0 : std::abs(a) < std::abs(b) ? a : b; }

// One line of N + 1 subcells along `axis` (nodes first, first + stride, ...): HLLC fluxes
// between neighbouring subcells from minmod-limited linear reconstructions of h, u, v in each
// subcell (Toro 2009, section 13.4, on the LGL positions: a face value lies between the two
// node values, so it is >= 0), the penalties' face fluxes at both ends.
void sweep(const SubdomainNodes& q, const LglBasis& basis, Axis axis, int first, int stride,
           double scale, double beta, double h_dry, const Flux& flux_lo, const Flux& flux_hi,
           double* rate_h, double* rate_hu, double* rate_hv) {
  const int n = q.n1 - 1;
  const std::vector<double>& xi = basis.nodes;
  const std::vector<double>& w = basis.weights;
  std::array<double, 17> slope_h{}, slope_u{}, slope_v{};
  for (int i = 1; i < n; ++i) {
    const int c = first + i * stride;
    const double dl = xi[i] - xi[i - 1], dr = xi[i + 1] - xi[i];
    slope_h[i] = minmod((q.h[c] - q.h[c - stride]) / dl, (q.h[c + stride] - q.h[c]) / dr);
    slope_u[i] = minmod((q.u[c] - q.u[c - stride]) / dl, (q.u[c + stride] - q.u[c]) / dr);
    slope_v[i] = minmod((q.v[c] - q.v[c - stride]) / dl, (q.v[c + stride] - q.v[c]) / dr);
  }
  const auto add = [&](int c, double factor, const Flux& f) {
    rate_h[c] += factor * f.h;
    rate_hu[c] += factor * f.hu;
    rate_hv[c] += factor * f.hv;
  };
  double face = -1.0;
  for (int i = 0; i < n; ++i) {
    face += w[i];  // the subcell face between nodes i and i + 1
    const int a = first + i * stride, b = a + stride;
    const double da = face - xi[i], db = face - xi[i + 1];
    const fv::FaceState lo{q.h[a] + slope_h[i] * da, q.u[a] + slope_u[i] * da,
                           q.v[a] + slope_v[i] * da, q.k[a]};
    const fv::FaceState hi{q.h[b] + slope_h[i + 1] * db, q.u[b] + slope_u[i + 1] * db,
                           q.v[b] + slope_v[i + 1] * db, q.k[b]};
    const fv::FaceParams params{0.5 * (q.g_z[a] + q.g_z[b]), beta, h_dry};
    const Flux f =
        axis == Axis::x ? fv::hllc_flux_x(lo, hi, params) : fv::hllc_flux_y(lo, hi, params);
    add(a, -scale / w[i], f);     // leaves subcell i ...
    add(b, scale / w[i + 1], f);  // ... and enters i + 1
  }
  add(first, -scale / w[0], flux_lo);               // outward along -axis
  add(first + n * stride, -scale / w[n], flux_hi);  // outward along +axis
}

}  // namespace

void subcell_rates(const SubdomainNodes& q, const LglBasis& basis, double sx, double sy,
                   double beta, double h_dry, const Flux* face_flux, double* rate_h,
                   double* rate_hu, double* rate_hv) {
  const int n1 = q.n1;
  for (int c = 0; c < n1 * n1; ++c) {
    rate_h[c] = 0.0;
    rate_hu[c] = q.g_x[c] * q.h[c];  // S = g_x h (section 4.1)
    rate_hv[c] = 0.0;
  }
  for (int j = 0; j < n1; ++j) {
    sweep(q, basis, Axis::x, j * n1, 1, sx, beta, h_dry, face_flux[j], face_flux[n1 + j], rate_h,
          rate_hu, rate_hv);
  }
  for (int i = 0; i < n1; ++i) {
    sweep(q, basis, Axis::y, i, n1, sy, beta, h_dry, face_flux[2 * n1 + i], face_flux[3 * n1 + i],
          rate_h, rate_hu, rate_hv);
  }
}

SubcellIndicator::SubcellIndicator(const LglBasis& basis, double h_dry, double max_blend)
    : order_(basis.order),
      h_dry_(h_dry),
      max_blend_(max_blend),
      projection_(modal_projection(basis)) {}

double SubcellIndicator::sensor(const double* h) const {
  // s = log10 of the share of the modes from N/2 up (Persson & Peraire 2006, eq. 7), ramped
  // from 10^(s0 - kappa) to 10^(s0 + kappa) (eq. 8).
  const double s = modal_decay_indicator(projection_, h, order_ / 2);
  return std::min(sensor_ramp(s, sensor_settings_.threshold, sensor_settings_.width), max_blend_);
}

double SubcellIndicator::blending_factor(const double* h, double sensor) const {
  const int n2 = (order_ + 1) * (order_ + 1);
  const auto [lo, hi] = std::minmax_element(h, h + n2);
  if (!(*hi >= h_dry_)) return 0.0;  // dry: nothing moves
  if (!(*lo >= h_dry_)) return 1.0;  // a wet/dry front
  return sensor;
}

}  // namespace debris::shallow::smpm
