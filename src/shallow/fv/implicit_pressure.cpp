// Linearly implicit k(div) correction of the finite-volume solver (see the header).
#include "debris/shallow/fv/implicit_pressure.hpp"

namespace debris::shallow::fv {
namespace {

bool is_wall(BoundaryType type) { return type != BoundaryType::outflow; }

// One axis of the grid at a cell: its index i of n along the axis, the stride between
// neighbours, and the boundary types at both ends.
struct Line {
  int i, n;
  long stride;
  BoundaryType low, high;
};

// (v_+ - v_-) / 2 with the ghosts of a velocity's normal component: reflected at a wall,
// copied at an outflow.
double velocity_difference(const Line& l, const double* v, long c) {
  const double up = l.i + 1 < l.n ? v[c + l.stride] : (is_wall(l.high) ? -v[c] : v[c]);
  const double down = l.i > 0 ? v[c - l.stride] : (is_wall(l.low) ? -v[c] : v[c]);
  return 0.5 * (up - down);
}

// (p_+ - p_-) / 2 with the ghosts of a stress: mirrored at a wall, reflected (zero on the
// boundary) at an outflow; the negative adjoint of velocity_difference.
double stress_difference(const Line& l, const double* p, long c) {
  const double up = l.i + 1 < l.n ? p[c + l.stride] : (is_wall(l.high) ? p[c] : -p[c]);
  const double down = l.i > 0 ? p[c - l.stride] : (is_wall(l.low) ? p[c] : -p[c]);
  return 0.5 * (up - down);
}

// sum_m A_m D_mc^2 (2 d)^2 along the line: the neighbours' share of a cell's own velocity,
// and its own through the ghosts at the ends (D_cc = +-1/(2 d) there).
double diagonal_weight(const Line& l, const std::vector<double>& a, long c) {
  double own = 0;
  if (l.i == 0) own += is_wall(l.low) ? 1.0 : -1.0;
  if (l.i == l.n - 1) own += is_wall(l.high) ? -1.0 : 1.0;
  double sum = own * own * a[c];
  if (l.i + 1 < l.n) sum += a[c + l.stride];
  if (l.i > 0) sum += a[c - l.stride];
  return 0.25 * sum;
}

Line x_line(const CellGrid& g, int i) {
  return {i, g.nx, 1, g.boundaries.x_min, g.boundaries.x_max};
}
Line y_line(const CellGrid& g, int j) {
  return {j, g.ny, g.nx, g.boundaries.y_min, g.boundaries.y_max};
}

}  // namespace

void cell_divergence(const CellGrid& grid, const double* u_x, const double* u_y, double* div) {
  const double inv_dx = 1.0 / grid.dx, inv_dy = 1.0 / grid.dy;
#pragma omp parallel for schedule(static)
  for (int j = 0; j < grid.ny; ++j) {
    for (int i = 0; i < grid.nx; ++i) {
      const long c = static_cast<long>(j) * grid.nx + i;
      div[c] = velocity_difference(x_line(grid, i), u_x, c) * inv_dx +
               velocity_difference(y_line(grid, j), u_y, c) * inv_dy;
    }
  }
}

void cell_gradient(const CellGrid& grid, const double* p, double* g_x, double* g_y) {
  const double inv_dx = 1.0 / grid.dx, inv_dy = 1.0 / grid.dy;
#pragma omp parallel for schedule(static)
  for (int j = 0; j < grid.ny; ++j) {
    for (int i = 0; i < grid.nx; ++i) {
      const long c = static_cast<long>(j) * grid.nx + i;
      g_x[c] = stress_difference(x_line(grid, i), p, c) * inv_dx;
      g_y[c] = stress_difference(y_line(grid, j), p, c) * inv_dy;
    }
  }
}

ImplicitPressure::ImplicitPressure(const CellGrid& grid) : grid_(grid) {
  const std::size_t n = static_cast<std::size_t>(grid_.nx) * grid_.ny;
  for (std::vector<double>* v : {&div_, &inverse_diagonal_x_, &inverse_diagonal_y_}) {
    v->assign(n, 0.0);
  }
  partial_.assign(static_cast<std::size_t>(grid_.ny), 0.0);
  cg_.resize(n);
}

void ImplicitPressure::grad_a_div(const std::vector<double>& a, const double* u_x,
                                  const double* u_y, double* g_x, double* g_y) {
  cell_divergence(grid_, u_x, u_y, div_.data());
  const long n = static_cast<long>(a.size());
#pragma omp parallel for schedule(static)
  for (long c = 0; c < n; ++c) div_[c] *= a[c];
  cell_gradient(grid_, div_.data(), g_x, g_y);
}

double ImplicitPressure::dot(const double* x_x, const double* x_y, const double* y_x,
                             const double* y_y) {
  const int nx = grid_.nx;
#pragma omp parallel for schedule(static)
  for (int j = 0; j < grid_.ny; ++j) {
    double sum = 0;
    for (long c = static_cast<long>(j) * nx; c < static_cast<long>(j + 1) * nx; ++c) {
      sum += x_x[c] * y_x[c] + x_y[c] * y_y[c];
    }
    partial_[j] = sum;
  }
  double total = 0;
  for (double p : partial_) total += p;  // in row order: thread-count independent
  return total;
}

CorrectionSolve ImplicitPressure::solve(const std::vector<double>& h, const std::vector<double>& a,
                                        const std::vector<unsigned char>& fixed, const double* w_x,
                                        const double* w_y, double dt, double tolerance,
                                        int max_iterations, double* z_x, double* z_y) {
  const long n = static_cast<long>(h.size());
  // b = dt Grad(A Div w) (z = 0 in the fixed cells), and the diagonal of
  // h + dt Div^T A Div for the preconditioner.
  grad_a_div(a, w_x, w_y, cg_.r_x.data(), cg_.r_y.data());
  const double wx = dt / (grid_.dx * grid_.dx), wy = dt / (grid_.dy * grid_.dy);
#pragma omp parallel for schedule(static)
  for (int j = 0; j < grid_.ny; ++j) {
    for (int i = 0; i < grid_.nx; ++i) {
      const long c = static_cast<long>(j) * grid_.nx + i;
      if (fixed[c]) {
        cg_.r_x[c] = cg_.r_y[c] = 0.0;
        inverse_diagonal_x_[c] = inverse_diagonal_y_[c] = 0.0;
        continue;
      }
      cg_.r_x[c] *= dt;
      cg_.r_y[c] *= dt;
      inverse_diagonal_x_[c] = 1.0 / (h[c] + wx * diagonal_weight(x_line(grid_, i), a, c));
      inverse_diagonal_y_[c] = 1.0 / (h[c] + wy * diagonal_weight(y_line(grid_, j), a, c));
    }
  }
  return conjugate_gradient(
      n,
      [&](const double* p_x, const double* p_y, double* q_x, double* q_y) {
        // q = h p - dt Grad(A Div p), 0 in the fixed cells.
        grad_a_div(a, p_x, p_y, q_x, q_y);
#pragma omp parallel for schedule(static)
        for (long c = 0; c < n; ++c) {
          q_x[c] = fixed[c] ? 0.0 : h[c] * p_x[c] - dt * q_x[c];
          q_y[c] = fixed[c] ? 0.0 : h[c] * p_y[c] - dt * q_y[c];
        }
      },
      [&](const double* r_x, const double* r_y, double* s_x, double* s_y) {
#pragma omp parallel for schedule(static)
        for (long c = 0; c < n; ++c) {
          s_x[c] = inverse_diagonal_x_[c] * r_x[c];
          s_y[c] = inverse_diagonal_y_[c] * r_y[c];
        }
      },
      [&](const double* x_x, const double* x_y, const double* y_x, const double* y_y) {
        return dot(x_x, x_y, y_x, y_y);
      },
      tolerance, max_iterations, cg_, z_x, z_y);
}

}  // namespace debris::shallow::fv
