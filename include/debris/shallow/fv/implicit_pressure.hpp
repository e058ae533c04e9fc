#pragma once
// Linearly implicit treatment of the regularised earth pressure k(div) in the finite-volume
// solver: the same chord linearisation as the SMPM's (smpm/implicit_pressure.hpp), k taken as
// k(0) + c^n div with c^n = (k(div^n) - k(0)) / div^n, the stages at k(0), and then
//
//   h u^{n+1} - dt Grad(A Div u^{n+1}) = h u**,   A = 1/2 g_z h^2 |c^n|,
//
// for the velocity correction z = u^{n+1} - u** in every wet cell (dry cells, h < h_dry, keep
// z = 0). Div and Grad are central differences of the cell values,
// Div(u)_ij = (u_i+1 - u_i-1) / (2 dx) + (v_j+1 - v_j-1) / (2 dy), so that Grad = -Div^T and
// the system is symmetric positive definite. Ghost cells: at a wall the normal velocity is
// reflected in Div and the stress mirrored (even) in Grad; at an open outflow the velocity is
// copied and the stress perturbation reflected (odd), zero on the boundary. Conjugate
// gradients with the operator's diagonal as preconditioner, sums in row order (results
// independent of the thread count).
#include <vector>

#include "debris/shallow/config.hpp"
#include "debris/shallow/conjugate_gradient.hpp"

namespace debris::shallow::fv {

// The cell grid the operators act on: nx x ny cells of dx x dy, index j nx + i.
struct CellGrid {
  int nx, ny;
  double dx, dy;
  Boundaries boundaries;
};

// div = Div(u_x, u_y) in every cell.
void cell_divergence(const CellGrid& grid, const double* u_x, const double* u_y, double* div);
// (g_x, g_y) = Grad(p) in every cell.
void cell_gradient(const CellGrid& grid, const double* p, double* g_x, double* g_y);

class ImplicitPressure {
 public:
  explicit ImplicitPressure(const CellGrid& grid);

  // Solves h z - dt Grad(A Div z) = dt Grad(A Div w) for z (w = u**), with z = 0 (and A = 0)
  // in the cells where fixed[c] != 0; A >= 0 per cell. Writes z into z_x, z_y. Stops at a
  // preconditioned residual of `tolerance` relative to the right-hand side's, or after
  // max_iterations.
  CorrectionSolve solve(const std::vector<double>& h, const std::vector<double>& a,
                        const std::vector<unsigned char>& fixed, const double* w_x,
                        const double* w_y, double dt, double tolerance, int max_iterations,
                        double* z_x, double* z_y);

  const CellGrid& grid() const { return grid_; }

 private:
  // (g_x, g_y) = Grad(A Div u).
  void grad_a_div(const std::vector<double>& a, const double* u_x, const double* u_y, double* g_x,
                  double* g_y);
  // sum_c (x_x y_x + x_y y_y), in row order.
  double dot(const double* x_x, const double* x_y, const double* y_x, const double* y_y);

  CellGrid grid_;
  std::vector<double> div_, inverse_diagonal_x_, inverse_diagonal_y_, partial_;
  ConjugateGradientWork cg_;
};

}  // namespace debris::shallow::fv
