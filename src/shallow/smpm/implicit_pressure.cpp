// Linearly implicit regularised earth pressure for SMPM (see implicit_pressure.hpp).
#include "debris/shallow/smpm/implicit_pressure.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <utility>

#include "debris/shallow/smpm/block.hpp"

namespace debris::shallow::smpm {
namespace {

bool is_wall(BoundaryType type) { return type != BoundaryType::outflow; }

// The subdomain's place in the grid: its index scale factors 2/L and its four neighbours
// (-1 at the domain boundary: west, east, south, north).
struct Subdomain {
  int n1;
  long base;
  double sx, sy, lift_x, lift_y;  // 2/L and the face lifting 2/(L w_0) (section 4.2)
  int west, east, south, north;
};

Subdomain subdomain(const OperatorGrid& g, int e) {
  const int n1 = g.basis->order + 1;
  const int ex = e % g.sub_x, ey = e / g.sub_x;
  const double sx = 2.0 / (g.faces_x[ex + 1] - g.faces_x[ex]);
  const double sy = 2.0 / (g.faces_y[ey + 1] - g.faces_y[ey]);
  const double w0 = g.basis->weights[0];
  return {n1,
          static_cast<long>(e) * n1 * n1,
          sx,
          sy,
          sx / w0,
          sy / w0,
          ex > 0 ? e - 1 : -1,
          ex < g.sub_x - 1 ? e + 1 : -1,
          ey > 0 ? e - g.sub_x : -1,
          ey < g.sub_y - 1 ? e + g.sub_x : -1};
}

// Div with central interface values: the collocation derivative plus, at a face node,
// (u* - u) . n / (w_0 L/2) (the weak form's face term at GLL quadrature), u* the average of
// both sides, 0 normal to a wall, the own value at an outflow.
template <int N1>
void divergence_block(const OperatorGrid& g, int e, const double* u_x, const double* u_y,
                      double* div) {
  using B = Block<N1>;
  const Subdomain s = subdomain(g, e);
  const int n = N1 == Eigen::Dynamic ? s.n1 : N1, last = n - 1;
  const typename B::ConstMap d(g.basis->differentiation.data(), n, n);
  const typename B::ConstMap ux(u_x + s.base, n, n), uy(u_y + s.base, n, n);
  typename B::Map out(div + s.base, n, n);
  // ((D (x) I) U)_ij = sum_m D_im U_mj, ((I (x) D) V)_ij = sum_m D_jm V_im (section 4.1).
  typename B::Mat dy_v(n, n);
  derivative_x(d, ux, out);
  derivative_y(d, uy, dy_v);
  out = s.sx * out + s.sy * dy_v;
  const long nn = static_cast<long>(n) * n;
  const Boundaries& bc = g.boundaries;
  for (int t = 0; t < n; ++t) {
    // West face (i = 0, n_x = -1) and east face (i = N, n_x = +1).
    if (s.west >= 0) {
      out(0, t) -= s.lift_x * 0.5 * (u_x[s.west * nn + t * n + last] - ux(0, t));
    } else if (is_wall(bc.x_min)) {
      out(0, t) += s.lift_x * ux(0, t);
    }
    if (s.east >= 0) {
      out(last, t) += s.lift_x * 0.5 * (u_x[s.east * nn + t * n] - ux(last, t));
    } else if (is_wall(bc.x_max)) {
      out(last, t) -= s.lift_x * ux(last, t);
    }
    // South face (j = 0, n_y = -1) and north face (j = N, n_y = +1).
    if (s.south >= 0) {
      out(t, 0) -= s.lift_y * 0.5 * (u_y[s.south * nn + last * n + t] - uy(t, 0));
    } else if (is_wall(bc.y_min)) {
      out(t, 0) += s.lift_y * uy(t, 0);
    }
    if (s.north >= 0) {
      out(t, last) += s.lift_y * 0.5 * (u_y[s.north * nn + t] - uy(t, last));
    } else if (is_wall(bc.y_max)) {
      out(t, last) -= s.lift_y * uy(t, last);
    }
  }
}

// Grad with central interface values: p* the average of both sides, the own value at a wall,
// 0 at an outflow (so that Grad = -Div^* in the quadrature inner product).
template <int N1>
void gradient_block(const OperatorGrid& g, int e, const double* p, double* g_x, double* g_y) {
  using B = Block<N1>;
  const Subdomain s = subdomain(g, e);
  const int n = N1 == Eigen::Dynamic ? s.n1 : N1, last = n - 1;
  const typename B::ConstMap d(g.basis->differentiation.data(), n, n);
  const typename B::ConstMap q(p + s.base, n, n);
  typename B::Map gx(g_x + s.base, n, n), gy(g_y + s.base, n, n);
  derivative_x(d, q, gx);
  derivative_y(d, q, gy);
  gx *= s.sx;
  gy *= s.sy;
  const long nn = static_cast<long>(n) * n;
  const Boundaries& bc = g.boundaries;
  for (int t = 0; t < n; ++t) {
    if (s.west >= 0) {
      gx(0, t) -= s.lift_x * 0.5 * (p[s.west * nn + t * n + last] - q(0, t));
    } else if (!is_wall(bc.x_min)) {
      gx(0, t) += s.lift_x * q(0, t);
    }
    if (s.east >= 0) {
      gx(last, t) += s.lift_x * 0.5 * (p[s.east * nn + t * n] - q(last, t));
    } else if (!is_wall(bc.x_max)) {
      gx(last, t) -= s.lift_x * q(last, t);
    }
    if (s.south >= 0) {
      gy(t, 0) -= s.lift_y * 0.5 * (p[s.south * nn + last * n + t] - q(t, 0));
    } else if (!is_wall(bc.y_min)) {
      gy(t, 0) += s.lift_y * q(t, 0);
    }
    if (s.north >= 0) {
      gy(t, last) += s.lift_y * 0.5 * (p[s.north * nn + t] - q(t, last));
    } else if (!is_wall(bc.y_max)) {
      gy(t, last) -= s.lift_y * q(t, last);
    }
  }
}

int subdomain_count(const OperatorGrid& g) { return g.sub_x * g.sub_y; }

template <typename Kernel>
void for_each_subdomain(const OperatorGrid& g, Kernel kernel) {
  const int count = subdomain_count(g);
#pragma omp parallel for schedule(static)
  for (int e = 0; e < count; ++e) kernel(e);
}

}  // namespace

void central_divergence(const OperatorGrid& grid, const double* u_x, const double* u_y,
                        double* div) {
  if (grid.basis->order == 8) {
    for_each_subdomain(grid, [&](int e) { divergence_block<9>(grid, e, u_x, u_y, div); });
  } else {
    for_each_subdomain(grid,
                       [&](int e) { divergence_block<Eigen::Dynamic>(grid, e, u_x, u_y, div); });
  }
}

void central_gradient(const OperatorGrid& grid, const double* p, double* g_x, double* g_y) {
  if (grid.basis->order == 8) {
    for_each_subdomain(grid, [&](int e) { gradient_block<9>(grid, e, p, g_x, g_y); });
  } else {
    for_each_subdomain(grid, [&](int e) { gradient_block<Eigen::Dynamic>(grid, e, p, g_x, g_y); });
  }
}

ImplicitPressure::ImplicitPressure(OperatorGrid grid) : grid_(std::move(grid)) {
  const std::size_t n = grid_.area->size();
  div_.assign(n, 0.0);
  cg_.resize(n);
  partial_.assign(static_cast<std::size_t>(subdomain_count(grid_)), 0.0);
  const std::size_t n1 = static_cast<std::size_t>(grid_.basis->order + 1);
  line_inverse_x_.assign(static_cast<std::size_t>(subdomain_count(grid_)) * n1 * n1 * n1, 0.0);
  line_inverse_y_.assign(line_inverse_x_.size(), 0.0);
}

void ImplicitPressure::grad_a_div(const std::vector<double>& a, const double* u_x,
                                  const double* u_y, double* g_x, double* g_y) {
  central_divergence(grid_, u_x, u_y, div_.data());
  const long n = static_cast<long>(a.size());
#pragma omp parallel for schedule(static)
  for (long c = 0; c < n; ++c) div_[c] *= a[c];
  central_gradient(grid_, div_.data(), g_x, g_y);
}

void ImplicitPressure::apply(const std::vector<double>& h, const std::vector<double>& a,
                             const std::vector<unsigned char>& fixed, double dt, const double* p_x,
                             const double* p_y, double* q_x, double* q_y) {
  grad_a_div(a, p_x, p_y, q_x, q_y);
  const long n = static_cast<long>(h.size());
  const std::vector<double>& area = *grid_.area;
#pragma omp parallel for schedule(static)
  for (long c = 0; c < n; ++c) {
    if (fixed[c]) {
      q_x[c] = q_y[c] = 0.0;
      continue;
    }
    q_x[c] = area[c] * (h[c] * p_x[c] - dt * q_x[c]);
    q_y[c] = area[c] * (h[c] * p_y[c] - dt * q_y[c]);
  }
}

void ImplicitPressure::line_blocks(const std::vector<double>& h, const std::vector<double>& a,
                                   const std::vector<unsigned char>& fixed, double dt) {
  using Mat = Block<Eigen::Dynamic>::Mat;
  const OperatorGrid& g = grid_;
  const std::vector<double>& area = *g.area;
  const Eigen::MatrixXd& d = g.basis->differentiation;
  const Boundaries& bc = g.boundaries;
  for_each_subdomain(g, [&](int e) {
    const Subdomain s = subdomain(g, e);
    const int n = s.n1, last = n - 1;
    const long nn = static_cast<long>(n) * n;
    // Div coefficient of the own velocity at a face node (sign -1 at the low face, +1 at the
    // high one): the own side's share of the average, or all of it at a wall.
    const auto own_lift = [&](int neighbour, BoundaryType type, double lift, double sign) {
      if (neighbour >= 0) return -sign * 0.5 * lift;
      return is_wall(type) ? -sign * lift : 0.0;
    };
    // The neighbour's coincident node sees half of the face velocity through the average.
    const auto across = [&](int neighbour, long node, double lift) {
      return neighbour >= 0 ? area[neighbour * nn + node] * a[neighbour * nn + node] *
                                  (0.5 * lift) * (0.5 * lift)
                            : 0.0;
    };
    // The line's block of M h + dt Div^T (M A) Div: Div rows node(m) of the line,
    // B_mk = scale D_mk + the face lift at m = k, plus the coincident nodes' share at the ends.
    const auto block = [&](auto node, double scale, double low_lift, double high_lift,
                           double low_across, double high_across, double* inverse) {
      Mat b = Mat::Zero(n, n), k = Mat::Zero(n, n);
      for (int m = 0; m < n; ++m) {
        for (int c = 0; c < n; ++c) b(m, c) = scale * d(m, c);
      }
      b(0, 0) += low_lift;
      b(last, last) += high_lift;
      for (int m = 0; m < n; ++m) b.row(m) *= std::sqrt(area[node(m)] * a[node(m)]);
      k.noalias() = dt * b.transpose() * b;
      for (int c = 0; c < n; ++c) k(c, c) += area[node(c)] * h[node(c)];
      k(0, 0) += dt * low_across;
      k(last, last) += dt * high_across;
      for (int c = 0; c < n; ++c) {
        if (!fixed[node(c)]) continue;
        k.row(c).setZero();
        k.col(c).setZero();
        k(c, c) = 1.0;
      }
      Mat identity = Mat::Identity(n, n);
      Eigen::Map<Mat> out(inverse, n, n);
      out = k.llt().solve(identity);
    };
    for (int j = 0; j < n; ++j) {  // x-lines for u_x
      block([&](int m) { return s.base + j * n + m; }, s.sx,
            own_lift(s.west, bc.x_min, s.lift_x, -1.0), own_lift(s.east, bc.x_max, s.lift_x, 1.0),
            across(s.west, j * n + last, s.lift_x), across(s.east, j * n, s.lift_x),
            &line_inverse_x_[(static_cast<std::size_t>(e) * n + j) * nn]);
    }
    for (int i = 0; i < n; ++i) {  // y-lines for u_y
      block([&](int m) { return s.base + m * n + i; }, s.sy,
            own_lift(s.south, bc.y_min, s.lift_y, -1.0), own_lift(s.north, bc.y_max, s.lift_y, 1.0),
            across(s.south, static_cast<long>(last) * n + i, s.lift_y),
            across(s.north, i, s.lift_y),
            &line_inverse_y_[(static_cast<std::size_t>(e) * n + i) * nn]);
    }
  });
}

namespace {

// s = K^-1 r on every line of subdomain e; K^-1 is symmetric, so row k is read contiguously.
template <int N1>
void precondition_block(int n, int e, const std::vector<double>& inverse_x,
                        const std::vector<double>& inverse_y, const double* r_x, const double* r_y,
                        double* s_x, double* s_y) {
  if constexpr (N1 != Eigen::Dynamic) n = N1;
  const long nn = static_cast<long>(n) * n, base = static_cast<long>(e) * nn;
  for (int j = 0; j < n; ++j) {
    const double* inv = &inverse_x[(static_cast<std::size_t>(e) * n + j) * nn];
    const double* r = r_x + base + j * n;
    for (int k = 0; k < n; ++k) {
      double sum = 0;
      for (int m = 0; m < n; ++m) sum += inv[k * n + m] * r[m];
      s_x[base + j * n + k] = sum;
    }
  }
  for (int i = 0; i < n; ++i) {
    const double* inv = &inverse_y[(static_cast<std::size_t>(e) * n + i) * nn];
    for (int k = 0; k < n; ++k) {
      double sum = 0;
      for (int m = 0; m < n; ++m) sum += inv[k * n + m] * r_y[base + m * n + i];
      s_y[base + k * n + i] = sum;
    }
  }
}

}  // namespace

void ImplicitPressure::precondition(const double* r_x, const double* r_y, double* s_x,
                                    double* s_y) {
  const int n = grid_.basis->order + 1;
  for_each_subdomain(grid_, [&](int e) {
    if (n == 9) {
      precondition_block<9>(n, e, line_inverse_x_, line_inverse_y_, r_x, r_y, s_x, s_y);
    } else {
      precondition_block<Eigen::Dynamic>(n, e, line_inverse_x_, line_inverse_y_, r_x, r_y, s_x,
                                         s_y);
    }
  });
}

double ImplicitPressure::dot(const double* x_x, const double* x_y, const double* y_x,
                             const double* y_y) {
  const long per = static_cast<long>(grid_.basis->order + 1) * (grid_.basis->order + 1);
  for_each_subdomain(grid_, [&](int e) {
    double sum = 0;
    for (long c = e * per; c < (e + 1) * per; ++c) sum += x_x[c] * y_x[c] + x_y[c] * y_y[c];
    partial_[e] = sum;
  });
  double total = 0;
  for (double p : partial_) total += p;  // in subdomain order: thread-count independent
  return total;
}

CorrectionSolve ImplicitPressure::solve(const std::vector<double>& h, const std::vector<double>& a,
                                        const std::vector<unsigned char>& fixed, const double* w_x,
                                        const double* w_y, double dt, double tolerance,
                                        int max_iterations, double* z_x, double* z_y) {
  const long n = static_cast<long>(h.size());
  const std::vector<double>& area = *grid_.area;
  // b = M dt Grad(A Div w), the right-hand side (z = 0 at the fixed nodes).
  grad_a_div(a, w_x, w_y, cg_.r_x.data(), cg_.r_y.data());
  line_blocks(h, a, fixed, dt);
#pragma omp parallel for schedule(static)
  for (long c = 0; c < n; ++c) {
    const double scale = fixed[c] ? 0.0 : area[c] * dt;
    cg_.r_x[c] *= scale;
    cg_.r_y[c] *= scale;
  }
  return conjugate_gradient(
      n,
      [&](const double* p_x, const double* p_y, double* q_x, double* q_y) {
        apply(h, a, fixed, dt, p_x, p_y, q_x, q_y);
      },
      [&](const double* r_x, const double* r_y, double* s_x, double* s_y) {
        precondition(r_x, r_y, s_x, s_y);
      },
      [&](const double* x_x, const double* x_y, const double* y_x, const double* y_y) {
        return dot(x_x, x_y, y_x, y_y);
      },
      tolerance, max_iterations, cg_, z_x, z_y);
}

}  // namespace debris::shallow::smpm
