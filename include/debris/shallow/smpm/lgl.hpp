#pragma once
// Legendre–Gauss–Lobatto (LGL) nodes, quadrature weights and the nodal differentiation matrix
// on [-1, 1] (physics/depth-integrated.md section 4.1; Canuto et al. 2006, section 2.3).
#include <Eigen/Core>
#include <vector>

namespace debris::shallow::smpm {

// P_n(x), the Legendre polynomial of degree n, by the three-term recurrence.
double legendre(int n, double x);

// The LGL basis of degree N: nodes xi_0 = -1 < ... < xi_N = 1, weights, differentiation matrix.
struct LglBasis {
  int order = 0;                    // N
  std::vector<double> nodes;        // xi_j, N + 1 values
  std::vector<double> weights;      // w_j = 2 / (N (N+1) P_N(xi_j)^2)
  Eigen::MatrixXd differentiation;  // D_ij = P_N(xi_i) / (P_N(xi_j) (xi_i - xi_j)), i != j
  // Smallest node spacing xi_1 - xi_0 on [-1, 1] (0.100242 at N = 8).
  double min_spacing() const { return nodes[1] - nodes[0]; }
};

// Throws std::invalid_argument for N outside 1..64.
LglBasis lgl_basis(int order);

// Lagrange interpolation from the nodal values at `nodes` to `points`: row p holds the
// cardinal functions l_j(points[p]) (barycentric form; exact at coincident points).
Eigen::MatrixXd interpolation_matrix(const std::vector<double>& nodes,
                                     const std::vector<double>& points);

}  // namespace debris::shallow::smpm
