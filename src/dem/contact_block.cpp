// The linear sphere-sphere contact for a block of pairs, one pair per SIMD lane
// (physics/sph-dem.md section 9.2): sphere_sphere and contact_force of contact_geometry.hpp
// and contact_model.hpp, each branch a select.
#include "debris/dem/contact_block.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace debris::dem {

void linear_sphere_contacts(const ContactBlockInput& in, long first, int count, double dt,
                            ContactBlockOutput& out) {
  const double* __restrict x = in.position;
  const double* __restrict v = in.velocity;
  const double* __restrict w = in.angular_velocity;
  const double* __restrict radius = in.radius;
  const double* __restrict mass = in.mass;
  const std::int32_t* __restrict fixed = in.fixed;
  const std::uint32_t* __restrict pairs = in.pairs;
  // The tangential springs, read as doubles (the lanes gather them): a history is 7 doubles,
  // the tangential spring first.
  static_assert(sizeof(ContactHistory) == 7 * sizeof(double) &&
                offsetof(ContactHistory, tangential) == 0);
  constexpr long kHistoryStride = sizeof(ContactHistory) / sizeof(double);
  const double* __restrict history = in.history[0].tangential.data();
  const double k_n = in.normal_stiffness, k_t = in.tangential_stiffness, mu = in.friction;
  const double gamma_n = in.normal_damping_rate, gamma_t = in.tangential_damping_rate;
  const double damping_factor = in.restitution_factor;
  const double lx = in.period[0], ly = in.period[1], lz = in.period[2];
  const long spheres = in.spheres;
  // Always a whole block, the lanes past `count` repeating the last pair (their outputs are
  // not read): no remainder loop, so a pair's arithmetic is the same in every lane.
#pragma omp simd simdlen(8)
  for (int k = 0; k < kContactBlock; ++k) {
    const long p = first + std::min(k, count - 1);
    // A wall pair (j >= spheres) reads sphere i twice and is not touching here.
    const long i = pairs[2 * p], second = pairs[2 * p + 1];
    const bool sphere_pair = second < spheres;
    const long j = sphere_pair ? second : i;
    // The minimum image (DemSystem::separation), then x_1 - x_2 with x_2 the image next to
    // sphere i, as sphere_pair and sphere_sphere compute it.
    const auto image = [](double d, double period) {
      return period > 0 && d > 0.5 * period    ? d - period
             : period > 0 && d < -0.5 * period ? d + period
                                               : d;
    };
    const double xi = x[3 * i], yi = x[3 * i + 1], zi = x[3 * i + 2];
    const double sx = image(xi - x[3 * j], lx), sy = image(yi - x[3 * j + 1], ly),
                 sz = image(zi - x[3 * j + 2], lz);
    const double dx = xi - (xi - sx), dy = yi - (yi - sy), dz = zi - (zi - sz);
    const double r1 = radius[i], r2 = radius[j], reach = r1 + r2;
    const double distance2 = dx * dx + dy * dy + dz * dz;
    const bool touching = sphere_pair && distance2 < reach * reach && distance2 > 0;
    // n = x_12 / |x_12|, delta = R_1 + R_2 - |x_12|, arms to the middle of the overlap
    const double distance = std::sqrt(touching ? distance2 : 1.0);
    const double inverse = 1.0 / distance;
    const double nx = inverse * dx, ny = inverse * dy, nz = inverse * dz;
    const double overlap = r1 + r2 - distance;
    const double s1 = -(r1 - 0.5 * overlap), s2 = r2 - 0.5 * overlap;
    const double a1x = s1 * nx, a1y = s1 * ny, a1z = s1 * nz;
    const double a2x = s2 * nx, a2y = s2 * ny, a2z = s2 * nz;
    // m_e = m_1 m_2 / (m_1 + m_2), the free body's mass against a fixed one (section 9.1)
    const double m1 = mass[i], m2 = mass[j];
    const std::int32_t fixity = fixed[i] | (fixed[j] << 1);  // both read, then selected
    const double m_e = (fixity & 2) ? m1 : (fixity & 1) ? m2 : m1 * m2 / (m1 + m2);
    // G_n = m_e gamma_n, or 2 |ln e| sqrt(K_n m_e) / sqrt(pi^2 + ln^2 e) (section 9.2)
    const double g_n = gamma_n > 0 ? m_e * gamma_n : damping_factor * std::sqrt(k_n * m_e);
    const double g_t = m_e * gamma_t;
    // v_rel = (v_1 + w_1 x r_1c) - (v_2 + w_2 x r_2c)
    const double w1x = w[3 * i], w1y = w[3 * i + 1], w1z = w[3 * i + 2];
    const double w2x = w[3 * j], w2y = w[3 * j + 1], w2z = w[3 * j + 2];
    const double rvx = (v[3 * i] + (w1y * a1z - w1z * a1y)) - (v[3 * j] + (w2y * a2z - w2z * a2y));
    const double rvy =
        (v[3 * i + 1] + (w1z * a1x - w1x * a1z)) - (v[3 * j + 1] + (w2z * a2x - w2x * a2z));
    const double rvz =
        (v[3 * i + 2] + (w1x * a1y - w1y * a1x)) - (v[3 * j + 2] + (w2x * a2y - w2y * a2x));
    const double v_n = rvx * nx + rvy * ny + rvz * nz;
    const double vtx = rvx - v_n * nx, vty = rvy - v_n * ny, vtz = rvz - v_n * nz;
    // F_n = max(0, K_n delta - G_n v_n) (section 9.2)
    const double f_n = std::max(0.0, k_n * overlap - g_n * v_n);
    // xi turned into the tangent plane keeping |xi|, then xi += v_t dt, F_t = -K_t xi capped
    // at mu F_n (the history scaled to match), and F_t - G_t v_t capped (section 9.2)
    const long h = kHistoryStride * p;
    const double hx0 = history[h], hy0 = history[h + 1], hz0 = history[h + 2];
    const double length2 = hx0 * hx0 + hy0 * hy0 + hz0 * hz0;
    const double h_dot_n = hx0 * nx + hy0 * ny + hz0 * nz;
    const double px = hx0 - h_dot_n * nx, py = hy0 - h_dot_n * ny, pz = hz0 - h_dot_n * nz;
    const double projected2 = px * px + py * py + pz * pz;
    const bool turn = length2 > 0 && projected2 > 0;
    const double scale = turn ? std::sqrt(length2 / (turn ? projected2 : 1.0)) : 0.0;
    const double limit = mu * f_n;
    double hx = scale * px + dt * vtx, hy = scale * py + dt * vty, hz = scale * pz + dt * vtz;
    double sx_f = -k_t * hx, sy_f = -k_t * hy, sz_f = -k_t * hz;
    const double spring2 = sx_f * sx_f + sy_f * sy_f + sz_f * sz_f;
    const bool slide = spring2 > limit * limit;
    const double cap = slide ? limit / std::sqrt(slide ? spring2 : 1.0) : 1.0;
    hx = slide ? cap * hx : hx;
    hy = slide ? cap * hy : hy;
    hz = slide ? cap * hz : hz;
    sx_f = slide ? -k_t * hx : sx_f;
    sy_f = slide ? -k_t * hy : sy_f;
    sz_f = slide ? -k_t * hz : sz_f;
    const double ftx0 = sx_f - g_t * vtx, fty0 = sy_f - g_t * vty, ftz0 = sz_f - g_t * vtz;
    const double ft2 = ftx0 * ftx0 + fty0 * fty0 + ftz0 * ftz0;
    const bool over = ft2 > limit * limit;
    const double cut = over ? limit / std::sqrt(over ? ft2 : 1.0) : 1.0;
    const double ftx = over ? cut * ftx0 : ftx0, fty = over ? cut * fty0 : fty0,
                 ftz = over ? cut * ftz0 : ftz0;
    // F = F_n n + F_t; T_1 = r_1c x F, T_2 = r_2c x (-F)
    const double fx = f_n * nx + ftx, fy = f_n * ny + fty, fz = f_n * nz + ftz;
    out.touching[k] = touching;
    out.fx[k] = touching ? fx : 0.0;
    out.fy[k] = touching ? fy : 0.0;
    out.fz[k] = touching ? fz : 0.0;
    out.t1x[k] = touching ? a1y * fz - a1z * fy : 0.0;
    out.t1y[k] = touching ? a1z * fx - a1x * fz : 0.0;
    out.t1z[k] = touching ? a1x * fy - a1y * fx : 0.0;
    out.t2x[k] = touching ? a2y * -fz - a2z * -fy : 0.0;
    out.t2y[k] = touching ? a2z * -fx - a2x * -fz : 0.0;
    out.t2z[k] = touching ? a2x * -fy - a2y * -fx : 0.0;
    out.hx[k] = touching ? hx : 0.0;
    out.hy[k] = touching ? hy : 0.0;
    out.hz[k] = touching ? hz : 0.0;
    out.overlap[k] = touching ? overlap : 0.0;
  }
}

}  // namespace debris::dem
