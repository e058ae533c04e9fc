// The linear sphere-sphere contact for a block of pairs, one pair per SIMD lane
// (physics/sph-dem.md section 9.2): sphere_sphere and contact_force of contact_geometry.hpp
// and contact_model.hpp, each branch a select.
#include "debris/dem/contact_block.hpp"

#include <immintrin.h>

#include <algorithm>
#include <cmath>

namespace debris::dem {

void pack_contact_spheres(const SphereSet& s, std::vector<ContactSphere>& records) {
  const long n = static_cast<long>(s.size());
  records.resize(s.size());
#pragma omp parallel for schedule(static) if (n > 1024)
  for (long i = 0; i < n; ++i) {
    ContactSphere& r = records[i];
    for (int a = 0; a < 3; ++a) {
      r.position_radius[a] = s.position[i][a];
      r.velocity[a] = s.velocity[i][a];
      r.spin[a] = s.angular_velocity[i][a];
    }
    r.position_radius[3] = s.radius[i];
    r.velocity[3] = r.spin[3] = 0;
  }
}

namespace {

// The sphere values of a block's lanes, lane k for pair first + min(k, count - 1): a wall
// pair's lane reads sphere i twice.
struct BlockSpheres {
  alignas(64) double position_1[4][kContactBlock], position_2[4][kContactBlock];  // x, y, z, R
  alignas(64) double velocity_1[3][kContactBlock], velocity_2[3][kContactBlock];
  alignas(64) double spin_1[3][kContactBlock], spin_2[3][kContactBlock];
  alignas(64) std::int64_t sphere_pair[kContactBlock];  // 0 for a wall pair
};

#if defined(__AVX512F__)
// Lanes k .. k + 7 of the first n columns from a record of 8 spheres (4 doubles each): the
// records paired into 512-bit registers, interleaved, and each column picked from two of them.
// GCC vectorises the scalar version's reads element by element (a load and an insert per
// value and lane: half the instructions of a block), and gathers are slower still. The masked
// forms with every lane set: GCC 12's unmasked ones pass an undefined register through, which
// -Wuninitialized rejects.
constexpr __mmask8 kAll = 0xFF;

template <int n, double (ContactSphere::*record)[4]>
[[gnu::always_inline]] inline void transpose(const ContactSphere* const spheres[8],
                                             double (*columns)[kContactBlock], int k) {
  __m512d z[4];
  for (int r = 0; r < 4; ++r) {
    z[r] =
        _mm512_maskz_insertf64x4(kAll, _mm512_castpd256_pd512(_mm256_load_pd(spheres[r]->*record)),
                                 _mm256_load_pd(spheres[r + 4]->*record), 1);
  }
  // Of records a, b and e, f (rows r, r + 1, r + 4, r + 5): (a0 b0 a2 b2 e0 f0 e2 f2), and the
  // same of values 1 and 3.
  const __m512d even_01 = _mm512_maskz_unpacklo_pd(kAll, z[0], z[1]),
                odd_01 = _mm512_maskz_unpackhi_pd(kAll, z[0], z[1]);
  const __m512d even_23 = _mm512_maskz_unpacklo_pd(kAll, z[2], z[3]),
                odd_23 = _mm512_maskz_unpackhi_pd(kAll, z[2], z[3]);
  const __m512i value_01 = _mm512_set_epi64(13, 12, 5, 4, 9, 8, 1, 0);
  const __m512i value_23 = _mm512_set_epi64(15, 14, 7, 6, 11, 10, 3, 2);
  _mm512_store_pd(columns[0] + k, _mm512_maskz_permutex2var_pd(kAll, even_01, value_01, even_23));
  _mm512_store_pd(columns[1] + k, _mm512_maskz_permutex2var_pd(kAll, odd_01, value_01, odd_23));
  _mm512_store_pd(columns[2] + k, _mm512_maskz_permutex2var_pd(kAll, even_01, value_23, even_23));
  if constexpr (n > 3)
    _mm512_store_pd(columns[3] + k, _mm512_maskz_permutex2var_pd(kAll, odd_01, value_23, odd_23));
}

void gather_spheres(const ContactBlockInput& in, long first, int count, BlockSpheres& b) {
  static_assert(sizeof(ContactSphere) == 96);
  const __m512i lane = _mm512_set_epi64(7, 6, 5, 4, 3, 2, 1, 0);
  const __m512i last = _mm512_set1_epi64(first + count - 1);
  const __m512i spheres = _mm512_set1_epi64(in.spheres);
  const __m512i state = _mm512_set1_epi64(reinterpret_cast<std::intptr_t>(in.spheres_state));
  // The address of sphere i's record: state + 96 i = state + 64 i + 32 i.
  const auto record = [&](__m512i i) {
    return _mm512_add_epi64(state, _mm512_add_epi64(_mm512_maskz_slli_epi64(kAll, i, 6),
                                                    _mm512_maskz_slli_epi64(kAll, i, 5)));
  };
  for (int k = 0; k < kContactBlock; k += 8) {
    // The pairs' (i, j) words, i in the low half: 8 in a row, or the last repeated.
    const __m512i word =
        k + 8 <= count ? _mm512_loadu_si512(in.pairs + 2 * (first + k))
                       : _mm512_mask_i64gather_epi64(
                             _mm512_setzero_si512(), kAll,
                             _mm512_maskz_min_epi64(
                                 kAll, _mm512_add_epi64(_mm512_set1_epi64(first + k), lane), last),
                             in.pairs, 8);
    const __m512i i = _mm512_and_si512(word, _mm512_set1_epi64(0xffffffff));
    const __m512i second = _mm512_maskz_srli_epi64(kAll, word, 32);
    const __mmask8 sphere_pair = _mm512_cmplt_epi64_mask(second, spheres);
    _mm512_store_si512(b.sphere_pair + k, _mm512_maskz_set1_epi64(sphere_pair, 1));
    alignas(64) const ContactSphere* sphere_1[8];
    alignas(64) const ContactSphere* sphere_2[8];
    _mm512_store_si512(sphere_1, record(i));
    _mm512_store_si512(sphere_2, record(_mm512_mask_blend_epi64(sphere_pair, i, second)));
    transpose<4, &ContactSphere::position_radius>(sphere_1, b.position_1, k);
    transpose<3, &ContactSphere::velocity>(sphere_1, b.velocity_1, k);
    transpose<3, &ContactSphere::spin>(sphere_1, b.spin_1, k);
    transpose<4, &ContactSphere::position_radius>(sphere_2, b.position_2, k);
    transpose<3, &ContactSphere::velocity>(sphere_2, b.velocity_2, k);
    transpose<3, &ContactSphere::spin>(sphere_2, b.spin_2, k);
  }
}
#else
void gather_spheres(const ContactBlockInput& in, long first, int count, BlockSpheres& b) {
  const ContactSphere* state = in.spheres_state;
  for (int k = 0; k < kContactBlock; ++k) {
    const long p = first + std::min(k, count - 1);
    const long i = in.pairs[2 * p], second = in.pairs[2 * p + 1];
    b.sphere_pair[k] = second < in.spheres;
    const long j = second < in.spheres ? second : i;
    for (int a = 0; a < 4; ++a) {
      b.position_1[a][k] = state[i].position_radius[a];
      b.position_2[a][k] = state[j].position_radius[a];
    }
    for (int a = 0; a < 3; ++a) {
      b.velocity_1[a][k] = state[i].velocity[a];
      b.velocity_2[a][k] = state[j].velocity[a];
      b.spin_1[a][k] = state[i].spin[a];
      b.spin_2[a][k] = state[j].spin[a];
    }
  }
}
#endif

}  // namespace

void linear_sphere_contacts(const ContactBlockInput& in, long first, int count, double dt,
                            ContactBlockOutput& out) {
  BlockSpheres b;
  gather_spheres(in, first, count, b);
  const double* __restrict normal_damping = in.normal_damping;
  const double* __restrict tangential_damping = in.tangential_damping;
  double* __restrict history_x = in.tangential_x;
  double* __restrict history_y = in.tangential_y;
  double* __restrict history_z = in.tangential_z;
  const double k_n = in.normal_stiffness, k_t = in.tangential_stiffness, mu = in.friction;
  const double lx = in.period[0], ly = in.period[1], lz = in.period[2];
  // Always a whole block, the lanes past `count` repeating the last pair (their outputs are
  // not read, their histories not stored): no remainder loop, so a pair's arithmetic is the
  // same in every lane. Every value is read as a vector: the spheres' from b, the pairs' own
  // of consecutive pairs from their arrays.
  const long last = count - 1;
#pragma omp simd simdlen(8)
  for (long k = 0; k < kContactBlock; ++k) {  // 64-bit lanes, like the doubles'
    const bool lane = k <= last;
    const long q = first + k;  // the pair, in the lanes that read and store its own values
    const bool sphere_pair = b.sphere_pair[k] != 0;
    // x_1 - x_2 with x_2 the image next to sphere i (DemSystem::separation)
    const auto image = [](double d, double period) {
      return period > 0 && d > 0.5 * period    ? d - period
             : period > 0 && d < -0.5 * period ? d + period
                                               : d;
    };
    const double xi = b.position_1[0][k], yi = b.position_1[1][k], zi = b.position_1[2][k];
    const double dx = image(xi - b.position_2[0][k], lx), dy = image(yi - b.position_2[1][k], ly),
                 dz = image(zi - b.position_2[2][k], lz);
    const double r1 = b.position_1[3][k], r2 = b.position_2[3][k], reach = r1 + r2;
    const double distance2 = dx * dx + dy * dy + dz * dz;
    const bool touching = sphere_pair && distance2 < reach * reach && distance2 > 0;
    // n = x_12 / |x_12|, delta = R_1 + R_2 - |x_12|, arms r_1c = s_1 n and r_2c = s_2 n to the
    // middle of the overlap
    const double distance = std::sqrt(touching ? distance2 : 1.0);
    const double inverse = 1.0 / distance;
    const double nx = inverse * dx, ny = inverse * dy, nz = inverse * dz;
    const double overlap = r1 + r2 - distance;
    const double s1 = -(r1 - 0.5 * overlap), s2 = r2 - 0.5 * overlap;
    const double g_n = lane ? normal_damping[q] : 0.0, g_t = lane ? tangential_damping[q] : 0.0;
    // v_rel = (v_1 + w_1 x r_1c) - (v_2 + w_2 x r_2c), w x r_c = s (w x n)
    const double w1x = b.spin_1[0][k], w1y = b.spin_1[1][k], w1z = b.spin_1[2][k];
    const double w2x = b.spin_2[0][k], w2y = b.spin_2[1][k], w2z = b.spin_2[2][k];
    const double rvx = (b.velocity_1[0][k] + s1 * (w1y * nz - w1z * ny)) -
                       (b.velocity_2[0][k] + s2 * (w2y * nz - w2z * ny));
    const double rvy = (b.velocity_1[1][k] + s1 * (w1z * nx - w1x * nz)) -
                       (b.velocity_2[1][k] + s2 * (w2z * nx - w2x * nz));
    const double rvz = (b.velocity_1[2][k] + s1 * (w1x * ny - w1y * nx)) -
                       (b.velocity_2[2][k] + s2 * (w2x * ny - w2y * nx));
    const double v_n = rvx * nx + rvy * ny + rvz * nz;
    const double vtx = rvx - v_n * nx, vty = rvy - v_n * ny, vtz = rvz - v_n * nz;
    // F_n = max(0, K_n delta - G_n v_n) (section 9.2)
    const double f_n = std::max(0.0, k_n * overlap - g_n * v_n);
    // xi turned into the tangent plane keeping |xi|, then xi += v_t dt, F_t = -K_t xi capped
    // at mu F_n (the history scaled to match), and F_t - G_t v_t capped (section 9.2)
    const double hx0 = lane ? history_x[q] : 0.0, hy0 = lane ? history_y[q] : 0.0,
                 hz0 = lane ? history_z[q] : 0.0;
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
    // F = F_n n + F_t; T_1 = r_1c x F = s_1 (n x F), T_2 = r_2c x (-F) = -s_2 (n x F)
    const double fx = f_n * nx + ftx, fy = f_n * ny + fty, fz = f_n * nz + ftz;
    const double cx = ny * fz - nz * fy, cy = nz * fx - nx * fz, cz = nx * fy - ny * fx;
    out.touching[k] = touching;
    out.fx[k] = touching ? fx : 0.0;
    out.fy[k] = touching ? fy : 0.0;
    out.fz[k] = touching ? fz : 0.0;
    out.t1x[k] = touching ? s1 * cx : 0.0;
    out.t1y[k] = touching ? s1 * cy : 0.0;
    out.t1z[k] = touching ? s1 * cz : 0.0;
    out.t2x[k] = touching ? -s2 * cx : 0.0;
    out.t2y[k] = touching ? -s2 * cy : 0.0;
    out.t2z[k] = touching ? -s2 * cz : 0.0;
    if (lane && sphere_pair) {
      history_x[q] = touching ? hx : 0.0;
      history_y[q] = touching ? hy : 0.0;
      history_z[q] = touching ? hz : 0.0;
    }
  }
}

}  // namespace debris::dem
