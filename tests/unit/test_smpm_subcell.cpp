// Subcell finite-volume blending of the SMPM (smpm/subcell.hpp): the subcell rates keep a
// uniform flow, change the volume only through the face fluxes and are exact on linear data;
// the blending factor (after Hennemann et al. 2021) and the modal shell energies.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "debris/shallow/smpm/filter.hpp"
#include "debris/shallow/smpm/penalty.hpp"
#include "debris/shallow/smpm/subcell.hpp"

namespace {
using namespace debris::shallow;
using namespace debris::shallow::smpm;

constexpr double kGz = 9.81;

// One subdomain's node arrays, i fastest, filled from f(xi, eta) -> {h, u, v}.
struct Nodes {
  explicit Nodes(const LglBasis& b) : n1(b.order + 1) {
    for (std::vector<double>* a : {&h, &hu, &hv, &u, &v, &k, &g_z, &g_x}) a->assign(n1 * n1, 0.0);
  }
  template <typename F>
  void fill(const LglBasis& b, F f) {
    for (int j = 0; j < n1; ++j) {
      for (int i = 0; i < n1; ++i) {
        const int c = j * n1 + i;
        const auto [hc, uc, vc] = f(b.nodes[i], b.nodes[j]);
        h[c] = hc;
        u[c] = uc;
        v[c] = vc;
        hu[c] = hc * uc;
        hv[c] = hc * vc;
        k[c] = 1.0;
        g_z[c] = kGz;
      }
    }
  }
  SubdomainNodes view() const {
    return {n1,       h.data(), hu.data(),  hv.data(), u.data(),
            v.data(), k.data(), g_z.data(), g_x.data()};
  }
  NodeState node(int c) const { return {h[c], hu[c], hv[c], u[c], v[c], k[c], g_z[c]}; }
  int n1;
  std::vector<double> h, hu, hv, u, v, k, g_z, g_x;
};

// F*_n at each face node from the node's own state alone: n F(q) (a consistent flux).
std::vector<Flux> physical_face_fluxes(const Nodes& q) {
  const int n1 = q.n1, n = n1 - 1;
  std::vector<Flux> f(4 * n1);
  for (int t = 0; t < n1; ++t) {
    const auto outward = [](const Flux& g, double sign) {
      return Flux{sign * g.h, sign * g.hu, sign * g.hv};
    };
    f[t] = outward(axis_flux(q.node(t * n1), Axis::x, 1.0), -1.0);
    f[n1 + t] = outward(axis_flux(q.node(t * n1 + n), Axis::x, 1.0), 1.0);
    f[2 * n1 + t] = outward(axis_flux(q.node(t), Axis::y, 1.0), -1.0);
    f[3 * n1 + t] = outward(axis_flux(q.node(n * n1 + t), Axis::y, 1.0), 1.0);
  }
  return f;
}

struct Rates {
  std::vector<double> h, hu, hv;
};

Rates rates(const Nodes& q, const LglBasis& b, double sx, double sy, const std::vector<Flux>& f) {
  Rates r{std::vector<double>(q.n1 * q.n1), std::vector<double>(q.n1 * q.n1),
          std::vector<double>(q.n1 * q.n1)};
  subcell_rates(q.view(), b, sx, sy, 1.0, 1e-6, f.data(), r.h.data(), r.hu.data(), r.hv.data());
  return r;
}

TEST(SmpmSubcell, UniformFlowHasZeroRates) {
  for (int order : {2, 5, 8}) {
    const LglBasis b = lgl_basis(order);
    Nodes q(b);
    q.fill(b, [](double, double) { return std::array{0.3, 0.7, -0.2}; });
    const Rates r = rates(q, b, 4.0, 10.0, physical_face_fluxes(q));
    for (int c = 0; c < q.n1 * q.n1; ++c) {
      EXPECT_NEAR(r.h[c], 0.0, 1e-12);
      EXPECT_NEAR(r.hu[c], 0.0, 1e-11);
      EXPECT_NEAR(r.hv[c], 0.0, 1e-11);
    }
  }
}

TEST(SmpmSubcell, VolumeChangesOnlyThroughTheFaceFluxes) {
  // sum_ij w_i w_j dh_ij/dt = -(2/L_x) sum_j w_j (F_W + F_E) - (2/L_y) sum_i w_i (G_S + G_N):
  // the interior subcell fluxes cancel, whatever the state (here random, with dry nodes).
  const LglBasis b = lgl_basis(8);
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> depth(-0.05, 0.4), speed(-2.0, 2.0);
  Nodes q(b);
  q.fill(b, [&](double, double) {
    const double h = std::max(depth(gen), 0.0);
    return std::array{h, h > 0 ? speed(gen) : 0.0, h > 0 ? speed(gen) : 0.0};
  });
  std::vector<Flux> f(4 * q.n1);
  for (Flux& g : f) g = {speed(gen), speed(gen), speed(gen)};
  const double sx = 4.0, sy = 2.5;
  const Rates r = rates(q, b, sx, sy, f);
  double total = 0, faces = 0, scale = 0;
  for (int j = 0; j < q.n1; ++j) {
    for (int i = 0; i < q.n1; ++i) {
      total += b.weights[i] * b.weights[j] * r.h[j * q.n1 + i];
      scale += b.weights[i] * b.weights[j] * std::abs(r.h[j * q.n1 + i]);
    }
    faces -= sx * b.weights[j] * (f[j].h + f[q.n1 + j].h);
    faces -= sy * b.weights[j] * (f[2 * q.n1 + j].h + f[3 * q.n1 + j].h);
  }
  EXPECT_GT(scale, 1.0);  // the state does move mass between subcells
  EXPECT_NEAR(total, faces, 1e-13 * scale);
}

TEST(SmpmSubcell, ReconstructionIsExactOnALinearFlow) {
  // h = 0.2 + 0.05 xi, u = 1, v = 0 along x: the minmod slopes recover the line, so every
  // subcell between two reconstructed faces (2 <= i <= N - 2; the end subcells keep a flat
  // state) gets -(2/L_x) d(hu)/dxi = -0.05 sx exactly; a first-order scheme gives
  // -(2/L_x) (h_i - h_{i-1}) / w_i instead (the node spacing is not the subcell width).
  const LglBasis b = lgl_basis(8);
  Nodes q(b);
  q.fill(b, [](double x, double) { return std::array{0.2 + 0.05 * x, 1.0, 0.0}; });
  const double sx = 4.0;
  const Rates r = rates(q, b, sx, 1.0, physical_face_fluxes(q));
  for (int j = 0; j < q.n1; ++j) {
    for (int i = 2; i < q.n1 - 2; ++i) EXPECT_NEAR(r.h[j * q.n1 + i], -0.05 * sx, 1e-12);
  }
}

TEST(SmpmSubcell, ShellEnergiesSumToTheL2Norm) {
  const LglBasis b = lgl_basis(8);
  Nodes q(b);
  // 1 + P_3(xi) P_5(eta): shells 0 (4) and 5 ((2/7)(2/11)).
  q.fill(b, [](double x, double y) {
    return std::array{1 + legendre(3, x) * legendre(5, y), 0.0, 0.0};
  });
  std::vector<double> shells(9);
  modal_shell_energies(modal_projection(b), q.h.data(), shells.data());
  for (int m = 0; m <= 8; ++m) {
    const double expected = m == 0 ? 4.0 : m == 5 ? (2.0 / 7) * (2.0 / 11) : 0.0;
    EXPECT_NEAR(shells[m], expected, 1e-12) << "shell " << m;
  }
}

TEST(SmpmSubcell, BlendingFactorFlagsFrontsAndJumps) {
  const LglBasis b = lgl_basis(8);
  const double h_dry = 1e-5;
  const SubcellIndicator indicator(b, h_dry, 0.5);
  Nodes q(b);
  const auto factor = [&](auto depth) {
    q.fill(b, [&](double x, double y) { return std::array{depth(x, y), 0.0, 0.0}; });
    return indicator.blending_factor(q.h.data(), indicator.sensor(q.h.data()));
  };
  EXPECT_EQ(factor([](double, double) { return 0.0; }), 0.0);  // dry: nothing to blend
  EXPECT_EQ(factor([](double x, double) { return x < 0.3 ? 0.1 : 0.0; }), 1.0);  // wet/dry
  // A smooth wet field (a polynomial of degree 3 in each direction): no blending.
  EXPECT_EQ(factor([](double x, double y) { return 0.2 + 0.05 * x * x * x - 0.02 * y; }), 0.0);
  // A jump between two wet states: the top shells hold a large share, alpha = max_blend.
  EXPECT_EQ(factor([](double x, double) { return x < 0.3 ? 0.3 : 0.1; }), 0.5);
  EXPECT_EQ(SubcellIndicator(b, h_dry, 0.0).sensor(q.h.data()), 0.0);
  // The front test does not depend on the sensor.
  q.fill(b, [&](double x, double) { return std::array{x < 0.3 ? 0.1 : 0.0, 0.0, 0.0}; });
  EXPECT_EQ(indicator.blending_factor(q.h.data(), 0.0), 1.0);
}

}  // namespace
