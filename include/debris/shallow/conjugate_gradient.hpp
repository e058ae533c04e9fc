#pragma once
// Preconditioned conjugate gradients for the implicit earth-pressure corrections of both
// shallow solvers (smpm/implicit_pressure.hpp, fv/implicit_pressure.hpp): a symmetric positive
// definite system on two-component node or cell vectors (x and y velocity corrections).
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace debris::shallow {

// Outcome of one correction solve.
struct CorrectionSolve {
  int iterations = 0;
  double residual = 0;  // final preconditioned residual norm relative to the initial one
  bool converged = true;
};

// The implicit k(div) corrections' iteration cap, beyond which the step fails with a named error.
constexpr int kCorrectionMaxIterations = 5000;

// Throws std::runtime_error naming the solver, the residual and the time t if `solve` did not
// converge.
inline void require_converged(const CorrectionSolve& solve, const std::string& solver, double t) {
  if (solve.converged) return;
  throw std::runtime_error(
      solver + ": the implicit earth-pressure correction did not converge in " +
      std::to_string(kCorrectionMaxIterations) + " iterations (relative residual " +
      std::to_string(solve.residual) + ") at t = " + std::to_string(t) + " s");
}

// The work vectors of conjugate_gradient, n values per component.
struct ConjugateGradientWork {
  std::vector<double> r_x, r_y, p_x, p_y, q_x, q_y, s_x, s_y;
  void resize(std::size_t n) {
    for (std::vector<double>* v : {&r_x, &r_y, &p_x, &p_y, &q_x, &q_y, &s_x, &s_y}) {
      v->assign(n, 0.0);
    }
  }
};

// Solves K z = b from z = 0 with w.r_x, w.r_y holding b on entry (Hestenes & Stiefel 1952;
// Saad 2003, algorithm 9.1). apply(p_x, p_y, q_x, q_y) computes q = K p,
// precondition(r_x, r_y, s_x, s_y) s = P r with P symmetric positive definite, and
// dot(x_x, x_y, y_x, y_y) the inner product summed in a fixed order (so that results do not
// depend on the thread count). Stops at a preconditioned residual of `tolerance` relative to
// the initial one, or after max_iterations (converged false).
template <class Apply, class Precondition, class Dot>
CorrectionSolve conjugate_gradient(long n, const Apply& apply, const Precondition& precondition,
                                   const Dot& dot, double tolerance, int max_iterations,
                                   ConjugateGradientWork& w, double* z_x, double* z_y) {
#pragma omp parallel for schedule(static)
  for (long c = 0; c < n; ++c) z_x[c] = z_y[c] = 0.0;
  precondition(w.r_x.data(), w.r_y.data(), w.s_x.data(), w.s_y.data());
#pragma omp parallel for schedule(static)
  for (long c = 0; c < n; ++c) {
    w.p_x[c] = w.s_x[c];
    w.p_y[c] = w.s_y[c];
  }
  CorrectionSolve out;
  double rs = dot(w.r_x.data(), w.r_y.data(), w.s_x.data(), w.s_y.data());
  const double rs0 = rs;
  if (!(rs0 > 0)) return out;  // nothing to correct
  out.converged = false;
  for (out.iterations = 1; out.iterations <= max_iterations; ++out.iterations) {
    apply(w.p_x.data(), w.p_y.data(), w.q_x.data(), w.q_y.data());
    const double alpha = rs / dot(w.p_x.data(), w.p_y.data(), w.q_x.data(), w.q_y.data());
#pragma omp parallel for schedule(static)
    for (long c = 0; c < n; ++c) {
      z_x[c] += alpha * w.p_x[c];
      z_y[c] += alpha * w.p_y[c];
      w.r_x[c] -= alpha * w.q_x[c];
      w.r_y[c] -= alpha * w.q_y[c];
    }
    precondition(w.r_x.data(), w.r_y.data(), w.s_x.data(), w.s_y.data());
    const double rs_next = dot(w.r_x.data(), w.r_y.data(), w.s_x.data(), w.s_y.data());
    out.residual = std::sqrt(rs_next / rs0);
    if (out.residual <= tolerance) {
      out.converged = true;
      break;
    }
    const double beta = rs_next / rs;
    rs = rs_next;
#pragma omp parallel for schedule(static)
    for (long c = 0; c < n; ++c) {
      w.p_x[c] = w.s_x[c] + beta * w.p_x[c];
      w.p_y[c] = w.s_y[c] + beta * w.p_y[c];
    }
  }
  if (!out.converged) out.iterations = max_iterations;
  return out;
}

}  // namespace debris::shallow
