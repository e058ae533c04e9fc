// Operators of the implicit earth-pressure correction (smpm/implicit_pressure.hpp): the central
// divergence is exact on a continuous polynomial field that walls see no flow through, the
// central gradient is minus its adjoint in the GLL inner product for every boundary type, and
// the conjugate-gradient correction solves h z - dt Grad(A Div z) = dt Grad(A Div w).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "debris/shallow/smpm/implicit_pressure.hpp"

namespace {
using namespace debris::shallow;
using namespace debris::shallow::smpm;

// Sub_x x Sub_y subdomains of degree N on [0, 1] x [0, 0.5]; coordinates and areas per node.
struct Grid {
  Grid(int order, int sub_x, int sub_y, Boundaries b) : basis(lgl_basis(order)) {
    const int n1 = order + 1;
    for (int i = 0; i <= sub_x; ++i) faces_x.push_back(1.0 * i / sub_x);
    for (int j = 0; j <= sub_y; ++j) faces_y.push_back(0.5 * j / sub_y);
    for (int e = 0; e < sub_x * sub_y; ++e) {
      const int ex = e % sub_x, ey = e / sub_x;
      const double lx = faces_x[ex + 1] - faces_x[ex], ly = faces_y[ey + 1] - faces_y[ey];
      for (int j = 0; j < n1; ++j) {
        for (int i = 0; i < n1; ++i) {
          x.push_back(faces_x[ex] + (basis.nodes[i] + 1) * 0.5 * lx);
          y.push_back(faces_y[ey] + (basis.nodes[j] + 1) * 0.5 * ly);
          area.push_back(basis.weights[i] * basis.weights[j] * 0.25 * lx * ly);
        }
      }
    }
    grid = {&basis, sub_x, sub_y, faces_x, faces_y, b, &area};
  }
  std::size_t size() const { return area.size(); }
  LglBasis basis;
  std::vector<double> faces_x, faces_y, x, y, area;
  OperatorGrid grid;
};

Boundaries walls() { return {}; }
Boundaries mixed() {
  Boundaries b;
  b.x_max = BoundaryType::outflow;
  b.y_min = BoundaryType::no_slip_wall;
  return b;
}

std::vector<double> random_field(std::size_t n, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> r(-1.0, 1.0);
  std::vector<double> f(n);
  for (double& v : f) v = r(gen);
  return f;
}

double inner(const std::vector<double>& area, const std::vector<double>& a,
             const std::vector<double>& b) {
  double s = 0;
  for (std::size_t n = 0; n < a.size(); ++n) s += area[n] * a[n] * b[n];
  return s;
}

TEST(SmpmImplicitPressure, DivergenceIsExactOnAContinuousFieldWithNoFlowThroughWalls) {
  // u = x (1 - x) y^2, v = x^3 y (0.5 - y): degree <= 5 in each variable, continuous, and
  // u n = 0 on every wall, so the interface and wall terms vanish and Div is the derivative.
  for (int order : {5, 8}) {
    const Grid g(order, 3, 2, walls());
    std::vector<double> u(g.size()), v(g.size()), div(g.size());
    for (std::size_t n = 0; n < g.size(); ++n) {
      const double x = g.x[n], y = g.y[n];
      u[n] = x * (1 - x) * y * y;
      v[n] = x * x * x * y * (0.5 - y);
    }
    central_divergence(g.grid, u.data(), v.data(), div.data());
    double worst = 0;
    for (std::size_t n = 0; n < g.size(); ++n) {
      const double x = g.x[n], y = g.y[n];
      const double exact = (1 - 2 * x) * y * y + x * x * x * (0.5 - 2 * y);
      worst = std::max(worst, std::abs(div[n] - exact));
    }
    EXPECT_LT(worst, 1e-11) << "N = " << order;
  }
}

TEST(SmpmImplicitPressure, DivergenceSeesTheFlowThroughAWall) {
  // A uniform u = 1 in a closed box: the walls take u* . n = 0, so Div is large at their nodes
  // and integrates to the flux of u* through the boundary, 0.
  const Grid g(4, 2, 1, walls());
  std::vector<double> u(g.size(), 1.0), v(g.size(), 0.0), div(g.size());
  central_divergence(g.grid, u.data(), v.data(), div.data());
  double total = 0, largest = 0;
  for (std::size_t n = 0; n < g.size(); ++n) {
    total += g.area[n] * div[n];
    largest = std::max(largest, std::abs(div[n]));
  }
  EXPECT_NEAR(total, 0.0, 1e-13);
  EXPECT_GT(largest, 1.0);
}

TEST(SmpmImplicitPressure, GradientIsMinusTheAdjointOfTheDivergence) {
  // <Div u, p>_M = -<u, Grad p>_M for random fields, at walls, no-slip walls and an outflow;
  // it fails with a wrong sign or weight in any face term.
  for (const Boundaries& b : {walls(), mixed()}) {
    for (int order : {3, 8}) {
      const Grid g(order, 3, 2, b);
      const std::size_t n = g.size();
      const std::vector<double> u = random_field(n, 1), v = random_field(n, 2),
                                p = random_field(n, 3);
      std::vector<double> div(n), gx(n), gy(n);
      central_divergence(g.grid, u.data(), v.data(), div.data());
      central_gradient(g.grid, p.data(), gx.data(), gy.data());
      const double left = inner(g.area, div, p);
      const double right = -(inner(g.area, u, gx) + inner(g.area, v, gy));
      EXPECT_NEAR(left, right, 1e-12 * std::abs(left)) << "N = " << order;
    }
  }
}

TEST(SmpmImplicitPressure, CorrectionSolvesItsSystem) {
  const Grid g(6, 3, 2, mixed());
  const std::size_t n = g.size();
  std::vector<double> h(n), a(n), wx = random_field(n, 4), wy = random_field(n, 5);
  std::vector<unsigned char> fixed(n, 0);
  const std::vector<double> r = random_field(n, 6);
  for (std::size_t c = 0; c < n; ++c) {
    h[c] = 0.02 + 0.01 * r[c];
    a[c] = 0.5 * 9.81 * h[c] * h[c] * 20.0;  // |k'| = 20 s
    fixed[c] = c % 37 == 0;                  // some near-dry nodes
    if (fixed[c]) a[c] = 0.0;
  }
  const double dt = 1e-3;  // dt D / dx_min^2 ~ 1e3: far beyond the explicit limit
  ImplicitPressure solver(g.grid);
  std::vector<double> zx(n), zy(n);
  const CorrectionSolve out =
      solver.solve(h, a, fixed, wx.data(), wy.data(), dt, 1e-12, 5000, zx.data(), zy.data());
  ASSERT_TRUE(out.converged);
  EXPECT_GT(out.iterations, 10);
  // The residual h z - dt Grad(A (Div z + Div w)) at every free node; 0 correction at fixed ones.
  std::vector<double> sx(n), sy(n), div(n), gx(n), gy(n);
  for (std::size_t c = 0; c < n; ++c) {
    sx[c] = zx[c] + wx[c];
    sy[c] = zy[c] + wy[c];
  }
  central_divergence(g.grid, sx.data(), sy.data(), div.data());
  for (std::size_t c = 0; c < n; ++c) div[c] *= a[c];
  central_gradient(g.grid, div.data(), gx.data(), gy.data());
  double worst = 0, scale = 0;
  for (std::size_t c = 0; c < n; ++c) {
    if (fixed[c]) {
      EXPECT_EQ(zx[c], 0.0);
      EXPECT_EQ(zy[c], 0.0);
      continue;
    }
    worst =
        std::max({worst, std::abs(h[c] * zx[c] - dt * gx[c]), std::abs(h[c] * zy[c] - dt * gy[c])});
    scale = std::max({scale, std::abs(h[c] * zx[c]), std::abs(h[c] * zy[c])});
  }
  EXPECT_LT(worst, 1e-8 * scale);
  // With A = 0 there is nothing to correct.
  const std::vector<double> none(n, 0.0);
  const CorrectionSolve idle =
      solver.solve(h, none, fixed, wx.data(), wy.data(), dt, 1e-12, 5000, zx.data(), zy.data());
  EXPECT_EQ(idle.iterations, 0);
  for (std::size_t c = 0; c < n; ++c) EXPECT_EQ(zx[c], 0.0);
}

}  // namespace
