// DEM plates as walls: the virtual particle of physics/sph-dem.md section 10.3 with the
// normalisation derived in plate_walls.hpp.
#include "debris/sph/plate_walls.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "debris/sph/fluid_terms.hpp"

namespace debris::sph {
namespace {

constexpr int kIntervals = 2048;
constexpr long kBlock = 1024;  // particles per partial sum of the loads

// 4-point Gauss-Legendre on [a, b] (exact to degree 7).
template <typename F>
double gauss4(F&& f, double a, double b) {
  static constexpr double x[4] = {-0.8611363115940526, -0.3399810435848563, 0.3399810435848563,
                                  0.8611363115940526};
  static constexpr double w[4] = {0.3478548451374538, 0.6521451548625461, 0.6521451548625461,
                                  0.3478548451374538};
  const double c = 0.5 * (a + b), half = 0.5 * (b - a);
  double s = 0;
  for (int k = 0; k < 4; ++k) s += w[k] * f(c + half * x[k]);
  return half * s;
}

}  // namespace

PlateIntegrals::PlateIntegrals(KernelType kernel, double h, double spacing)
    : kernel_(kernel), h_(h), spacing_(spacing), step_(2.0 * h / kIntervals) {
  const double eta2 = 0.01 * h * h;  // as in the pair loop
  const auto integrand = [&](double r) {
    const double f = kernel == KernelType::wendland_c2 ? WendlandC2(h).gradient_factor(r)
                                                       : CubicSpline(h).gradient_factor(r);
    return f * r * r * r / (r * r + eta2);  // F w r
  };
  table_.assign(kIntervals + 1, 0.0);
  for (int k = kIntervals - 1; k >= 0; --k)
    table_[k] = table_[k + 1] + gauss4(integrand, k * step_, (k + 1) * step_);
}

double PlateIntegrals::kernel_value(double r) const {
  return kernel_ == KernelType::wendland_c2 ? WendlandC2(h_).value(r) : CubicSpline(h_).value(r);
}

double PlateIntegrals::radial_viscous(double zeta) const {
  const double s = zeta / step_;
  const int k = std::min(static_cast<int>(s), kIntervals - 1);
  const double t = s - k;
  return (1.0 - t) * table_[k] + t * table_[k + 1];
}

PlateIntegrals::Terms PlateIntegrals::at(double d) const {
  Terms t;
  const double two_pi_dx = 2.0 * std::numbers::pi * spacing_;
  for (int m = 0;; ++m) {
    const double behind = (m + 0.5) * spacing_, zeta = std::max(d, 0.0) + behind;
    if (zeta >= 2.0 * h_) break;
    const double layer = two_pi_dx * zeta * kernel_value(zeta);  // dx 2 pi zeta W(zeta)
    t.pressure += layer;
    t.moment += behind * layer;
    t.viscous += two_pi_dx * zeta * radial_viscous(zeta);
  }
  return t;
}

void add_plate_forces(ParticleSet& f, const std::vector<Plate>& plates,
                      const PlateIntegrals& integrals, const FluidForceParameters& p,
                      const TaitEquation& eos, double spacing, double dt, PlateLoads& loads) {
  const std::size_t np = plates.size();
  loads.force.assign(np, {0.0, 0.0, 0.0});
  loads.backstop = loads.total = 0;
  const long n = static_cast<long>(f.size());
  if (np == 0 || n == 0) return;
  double m_min = f.mass[0];
  for (long i = 1; i < n; ++i) m_min = std::min(m_min, f.mass[i]);
  // Backstop spring K = 0.1 m_min / dt^2 on particles closer than dx/4 (section 10.1.4; the
  // threshold is explained in plate_walls.hpp).
  const double stiffness = 0.1 * m_min / (dt * dt), reach = 2.0 * p.h, eta2 = 0.01 * p.h * p.h;
  const double backstop_reach = 0.25 * spacing;
  const double mu_sum = 2.0 * p.viscosity;
  const long blocks = (n + kBlock - 1) / kBlock;
  // Per block and plate: force (3), backstop and total magnitudes.
  std::vector<double> partial(static_cast<std::size_t>(blocks) * np * 5, 0.0);
#pragma omp parallel for schedule(static)
  for (long b = 0; b < blocks; ++b) {
    double* sums = &partial[static_cast<std::size_t>(b) * np * 5];
    for (long i = b * kBlock; i < std::min(n, (b + 1) * kBlock); ++i) {
      for (std::size_t w = 0; w < np; ++w) {
        const Plate& plate = plates[w];
        const double d = plate_distance(plate, f.x[i], f.y[i], f.z[i]);
        if (d >= reach) continue;
        const double depth = std::max(d, 0.0);  // behind the plate: its values at the surface
        const double* nrm = plate.normal.data();
        const double rho_i = f.density[i], m_i = f.mass[i];
        const double g_n = p.gravity[0] * nrm[0] + p.gravity[1] * nrm[1] + p.gravity[2] * nrm[2];
        // p_s = p_i + rho_i g . (x_s - x_i), x_s - x_i = -d n, floored at 0 as at markers.
        const double p_s = std::max(0.0, f.pressure[i] - rho_i * depth * g_n);
        const double rho_s = eos.density(p_s);
        if (!(rho_s > 0)) continue;
        // Behind the surface p grows by rho_i |g . n| per metre (none under a dry ceiling).
        const double gradient = p_s > 0 ? -rho_i * g_n : std::max(0.0, -rho_i * g_n);
        const double vn = f.vx[i] * nrm[0] + f.vy[i] * nrm[1] + f.vz[i] * nrm[2];
        // Artificial viscosity with the image's ghost velocity 2 v_s - v_i (v_s = 0; section 10.3).
        const double pi_is = artificial_viscosity(2.0 * vn * depth, depth * depth, eta2, p.h,
                                                  0.5 * (f.sound_speed[i] + eos.sound_speed(rho_s)),
                                                  0.5 * (rho_i + rho_s), p.alpha, p.beta);
        const PlateIntegrals::Terms terms = integrals.at(depth);
        const double big_p = terms.pressure;
        // -sum_k m_k (p_i/rho_i^2 + p_k/rho_k^2 + Pi) F x_ik with rho_k = rho_s (pressure_factor):
        // rho_s (p_i/rho_i^2 + p_s/rho_s^2 + Pi) P n + (gradient/rho_s) M n.
        double normal =
            rho_s * (f.pressure[i] / (rho_i * rho_i) + p_s / (rho_s * rho_s) + pi_is) * big_p +
            gradient / rho_s * terms.moment;
        const double backstop = d < backstop_reach ? stiffness * (backstop_reach - d) / m_i : 0.0;
        normal += backstop;
        double ax = normal * nrm[0], ay = normal * nrm[1], az = normal * nrm[2];
        if (p.viscosity > 0 && p.no_slip_walls) {
          // Morris term with m_k/(rho_i rho_k) -> V_k/rho_i and the linear extension of v:
          // (mu_sum/rho_i) (Q(d)/d) v_i, with d at least dx/4 (a particle at the wall).
          const double d_v = std::max(d, 0.25 * spacing);
          const double q = d_v > depth ? integrals.at(d_v).viscous : terms.viscous;
          const double fv = mu_sum / rho_i * q / d_v;
          ax += fv * f.vx[i];
          ay += fv * f.vy[i];
          az += fv * f.vz[i];
        }
        f.ax[i] += ax;
        f.ay[i] += ay;
        f.az[i] += az;
        // Continuity with the wall velocity: rho_i sum_k V_k v_ik . x_ik F -> -rho_i P v_i . n.
        f.density_rate[i] -= rho_i * big_p * vn;
        double* s = sums + w * 5;
        s[0] -= m_i * ax;
        s[1] -= m_i * ay;
        s[2] -= m_i * az;
        s[3] += m_i * backstop;
        s[4] += m_i * std::sqrt(ax * ax + ay * ay + az * az);
      }
    }
  }
  for (long b = 0; b < blocks; ++b) {
    for (std::size_t w = 0; w < np; ++w) {
      const double* s = &partial[(static_cast<std::size_t>(b) * np + w) * 5];
      for (int a = 0; a < 3; ++a) loads.force[w][a] += s[a];
      loads.backstop += s[3];
      loads.total += s[4];
    }
  }
}

}  // namespace debris::sph
