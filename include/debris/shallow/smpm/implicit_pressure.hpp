#pragma once
// Linearly implicit treatment of the regularised earth pressure k(div) in SMPM.
//
// With the chord from div = 0, c^n = (k(div^n) - k(0)) / div^n < 0, k(div) is taken as
// k(0) + c^n div (a lagged secant, as for regularised Bingham flows), and the pressure
// 1/2 k g_z h^2 puts into the momentum equations the grad-div term grad(A div),
// A = 1/2 g_z h^2 |c^n|: a diffusion of the velocity with coefficient g_z h |c^n| / 2 (up to
// 3.6 m^2/s on the flume), whose explicit limit on the LGL spacing is ~2e-8 s. So the step
// runs its explicit stages with k(div^n) - c^n div^n = k(0) and then solves, for the velocity
// correction z at the nodes (linearly implicit Euler in the c part; derived):
//
//   h z - dt Grad(A Div z) = dt Grad(A Div u**),   u^{n+1} = u** + z,
//
// i.e. h u^{n+1} - dt Grad(A Div u^{n+1}) = h u**. Its amplification is 1/(1 + c), c >= 0,
// for every mode: unconditionally stable. Where tanh saturates (|div| >> eps_div, most of a moving
// flume) the chord stays |c| = (k_pass - k_act) / (2 |div|), so the pressure there is still
// implicit in div^{n+1}: a mode's divergence decays by 1/(1 + c), never reversed by an explicit k.
// The tangent k'(div^n), used before, vanishes there: k stayed explicit, flipped between k_act and
// k_pass from node to node every step, and that chatter drove thin nodes to tens of m/s (flume at
// 36 x 6: 55 m/s within 0.1 s; the explicit k(div) at its viscous step: 5.7 m/s within 0.0035 s,
// the most it could run). The stages must not carry c^n div^n themselves: the velocity they would
// drive (dt |c| g h / dx^2 ~ 1e3 times the rest) reaches the mass fluxes of the stages, which no
// velocity correction undoes (measured: a 1 mm/s mode grew into 0.2 m/s noise).
// Div and Grad are the collocation derivatives with central interface values (the
// DG-equivalent penalty's average; Bassi & Rebay 1997), so that Grad is exactly minus the
// adjoint of Div in the GLL quadrature inner product (summation by parts of the LGL
// derivative) and the system is symmetric positive definite: conjugate gradients, summed in a
// fixed order (results independent of the thread count), preconditioned by the exact blocks of
// the operator along each subdomain line (x-lines for the x component, y-lines for y; the
// couplings across interfaces and between the components are left out). That halves the
// iterations of point Jacobi (full-resolution flume: 116 instead of 214 per step). Grad is
// also the linearisation in k of the explicit pressure gradient (strong form + penalty with
// the averaged flux), so the explicit remainder carries none of the stiffness; div^n itself is
// evaluated from Div u^n.
// Boundaries: at walls the face's normal velocity is 0 in Div (the reflected ghost's average)
// and the own pressure in Grad; at an open outflow the own velocity in Div and a zero pressure
// perturbation in Grad. Both pairs keep Grad = -Div^*.
#include <vector>

#include "debris/shallow/config.hpp"
#include "debris/shallow/conjugate_gradient.hpp"
#include "debris/shallow/smpm/lgl.hpp"

namespace debris::shallow::smpm {

// The subdomain grid the operators act on: Sub_x x Sub_y subdomains of (N+1)^2 nodes, value
// index ((e (N+1)) + j) (N+1) + i as in SpectralSolver.
struct OperatorGrid {
  const LglBasis* basis;
  int sub_x, sub_y;
  std::vector<double> faces_x, faces_y;  // Sub_x + 1 and Sub_y + 1 interface coordinates
  Boundaries boundaries;
  const std::vector<double>* area;  // GLL quadrature area of every node
};

// div = Div(u_x, u_y) at every node.
void central_divergence(const OperatorGrid& grid, const double* u_x, const double* u_y,
                        double* div);
// (g_x, g_y) = Grad(p) at every node.
void central_gradient(const OperatorGrid& grid, const double* p, double* g_x, double* g_y);

class ImplicitPressure {
 public:
  explicit ImplicitPressure(OperatorGrid grid);

  // Solves h z - dt Grad(A Div z) = dt Grad(A Div w) for z (w = u**), with z = 0 (and A = 0) at the
  // nodes where fixed[n] != 0 (near-dry nodes, whose velocities stay explicit); A >= 0 per
  // node. Writes z into z_x, z_y (node arrays). Stops at a preconditioned residual of
  // `tolerance` relative to the right-hand side's, or after max_iterations.
  CorrectionSolve solve(const std::vector<double>& h, const std::vector<double>& a,
                        const std::vector<unsigned char>& fixed, const double* w_x,
                        const double* w_y, double dt, double tolerance, int max_iterations,
                        double* z_x, double* z_y);

  const OperatorGrid& grid() const { return grid_; }

 private:
  // (g_x, g_y) = Grad(A Div u).
  void grad_a_div(const std::vector<double>& a, const double* u_x, const double* u_y, double* g_x,
                  double* g_y);
  // q = M (h p - dt Grad(A Div p)), 0 at fixed nodes (M the quadrature areas).
  void apply(const std::vector<double>& h, const std::vector<double>& a,
             const std::vector<unsigned char>& fixed, double dt, const double* p_x,
             const double* p_y, double* q_x, double* q_y);
  // The inverses of the operator's blocks along each subdomain line (x-lines for the x
  // component, y-lines for y): the line-Jacobi preconditioner.
  void line_blocks(const std::vector<double>& h, const std::vector<double>& a,
                   const std::vector<unsigned char>& fixed, double dt);
  // s = P r with those blocks.
  void precondition(const double* r_x, const double* r_y, double* s_x, double* s_y);
  // sum_n (x_x y_x + x_y y_y), in subdomain order.
  double dot(const double* x_x, const double* x_y, const double* y_x, const double* y_y);

  OperatorGrid grid_;
  std::vector<double> div_;
  ConjugateGradientWork cg_;
  std::vector<double> partial_, line_inverse_x_, line_inverse_y_;
};

}  // namespace debris::shallow::smpm
