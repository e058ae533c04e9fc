#pragma once
// Spectral multidomain penalty method (SMPM) solver for the Savage–Hutter equations
// (physics/depth-integrated.md sections 1-4): Sub_x x Sub_y rectangular subdomains with
// (N+1)^2 tensor LGL nodes each, strong-form collocation with Rusanov face penalties
// tau = (2/L)/w_0, exponential modal filter, mean-preserving positivity limiter, limited
// Coulomb friction, SSP-RK(4,3) or SSP-RK3 time stepping, velocities desingularised at
// near-dry nodes (Kurganov & Petrova 2007; velocity.hpp), an optional shock filter
// (shock_filter.hpp) and optional subcell finite-volume blending (subcell.hpp).
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "debris/runtime/simulation.hpp"
#include "debris/shallow/config.hpp"
#include "debris/shallow/earth_pressure.hpp"
#include "debris/shallow/smpm/implicit_pressure.hpp"
#include "debris/shallow/smpm/lgl.hpp"
#include "debris/shallow/smpm/penalty.hpp"
#include "debris/shallow/smpm/shock_filter.hpp"
#include "debris/shallow/smpm/subcell.hpp"

namespace debris::shallow::smpm {

class SpectralSolver final : public runtime::Simulation {
 public:
  // Throws std::invalid_argument for an inconsistent configuration (order outside 2..16,
  // subdomains < 1, a terrain raster, ...).
  explicit SpectralSolver(const Config& config);

  std::string summary() const override;
  double time() const override { return time_; }
  long step_count() const override { return steps_; }
  double stable_time_step() const override;
  void advance(double dt) override;
  runtime::Diagnostics diagnostics() const override;
  io::Mesh mesh() const override;
  std::vector<runtime::Field> fields() const override;
  void save_state(io::CheckpointWriter& out) const override;
  void load_state(const io::CheckpointReader& in) override;
  bool state_is_finite() const override;

  const Config& config() const { return config_; }
  int order() const { return order_; }
  int subdomains_x() const { return sub_x_; }
  int subdomains_y() const { return sub_y_; }
  int subdomain_count() const { return sub_x_ * sub_y_; }
  int nodes_per_subdomain() const { return n2_; }
  long node_count() const { return static_cast<long>(n2_) * subdomain_count(); }
  const LglBasis& basis() const { return basis_; }
  // Value index ((e (N+1)) + j) (N+1) + i of node (i, j) of subdomain e = ey Sub_x + ex.
  long index(int e, int i, int j) const { return (static_cast<long>(e) * n1_ + j) * n1_ + i; }
  // Bed coordinates and GLL quadrature weight w_i w_j (L_x/2)(L_y/2) of every node.
  const std::vector<double>& node_x() const { return x_; }
  const std::vector<double>& node_y() const { return y_; }
  const std::vector<double>& node_area() const { return area_; }
  // Subdomain interfaces along x (Sub_x + 1 values) and y (Sub_y + 1 values).
  const std::vector<double>& faces_x() const { return faces_x_; }
  const std::vector<double>& faces_y() const { return faces_y_; }

  // Conserved state at the nodes, in value-index order.
  const std::vector<double>& depth() const { return state_.h; }
  const std::vector<double>& momentum_x() const { return state_.hu; }
  const std::vector<double>& momentum_y() const { return state_.hv; }
  // Replace the state (an initial velocity, a restored checkpoint); sizes must match.
  void set_state(const std::vector<double>& h, const std::vector<double>& hu,
                 const std::vector<double>& hv);
  // Volume inside (m^3, GLL quadrature) and volume that has left through outflow faces.
  double volume() const;
  double outflow_volume() const { return outflow_; }
  const EarthPressure& earth_pressure() const { return earth_pressure_; }
  // Steps x subdomains whose positivity limiter met a negative GLL mean beyond round-off
  // (|hbar| > 1e-12 h_dry; section 4.4: "a bug to report"); such a subdomain is emptied.
  long negative_mean_count() const { return negative_means_; }
  // Subdomains the shock filter touched in the last step (0 when it is off).
  long shock_filtered_count() const { return shocked_count_; }
  // Subdomains the subcell blending touched (alpha > 0 in some sub-step) in the last step.
  long subcell_blended_count() const { return blended_count_; }
  // Whether the regularised k(div) is treated linearly implicitly (implicit_pressure.hpp), and
  // the conjugate-gradient iterations of the last step's correction.
  bool implicit_earth_pressure() const { return implicit_ != nullptr; }
  int pressure_iterations() const { return pressure_iterations_; }

  // Benchmark and test hooks on the current state, each allocation-free: one evaluation of
  // L(q) (velocities, div, k, volume terms, sources, face penalties; the result in rate_*();
  // like every sub-step it resets hu, hv to h u, h v at near-dry nodes,
  // h < eps = max(30 h_dry, 3e-4 h_max(0)); with subcells, blended with the modal sensor of
  // the last step's start, which advance() evaluates once per step);
  // the end-of-step filter; the positivity limiter; one limited friction update of length dt.
  void evaluate_rhs();
  void filter_state();
  void limit_state();
  void friction_update(double dt);
  const std::vector<double>& rate_h() const { return rate_.h; }
  const std::vector<double>& rate_hu() const { return rate_.hu; }
  const std::vector<double>& rate_hv() const { return rate_.hv; }

 private:
  struct Conserved {
    std::vector<double> h, hu, hv;
  };
  // One forward-Euler sub-step of an SSP scheme (section 4.3):
  // q_out = a q^n + (1 - a) (q_s + c dt L(q_s)); friction with Delta = c dt (section 3).
  struct Stage {
    double a, c;
  };
  // A subdomain face: the axis it is normal to, its outward normal, the neighbour across it
  // (-1 at the domain boundary) and the boundary type there.
  struct FaceInfo {
    Axis axis;
    double normal;
    int neighbour;
    BoundaryType boundary;
  };

  // Node state as the face penalties see it.
  NodeState node_state(const Conserved& q, long n) const {
    return {q.h[n], q.hu[n], q.hv[n], u_[n], v_[n], k_[n], g_z_[n]};
  }
  FaceInfo face(int e, int f) const;
  // The depth below which subdomain e's velocities are desingularised: eps, or h_dry where the
  // last sub-step blended it wholly to subcells (alpha = 1), whose HLLC fluxes take near-dry
  // states as the finite-volume solver does (measured on Ritter, 40 subdomains: L1 0.00242
  // instead of 0.00268).
  double desingularisation_depth(int e) const {
    return subcell_ && blend_[e] >= 1.0 ? h_dry_ : eps_;
  }
  long face_node(int e, int f, int t) const;

  // The per-subdomain passes; each loop is a worksharing loop inside one parallel region.
  template <int N1>
  void volume_terms(Conserved& q, int e);
  void volume_pass(Conserved& q);
  void sensor_pass();
  void blending_pass(const Conserved& q);
  void blend_subcells(const Conserved& q, int e, double delta_t);
  void rhs_pass(Conserved& q);
  // The Rusanov flux of every interior face node, once per face (inside a parallel region).
  void interface_pass(const Conserved& q);
  // Index of the interior face f of subdomain e in interface_flux_ (its neighbour >= 0).
  long interface_index(int e, int f) const;
  void face_penalties(const Conserved& q, int e);
  void euler_update(const Conserved& from, Conserved& to, int e, Stage stage, double dt);
  void limit_subdomain(Conserved& q, int e);
  void friction_subdomain(const Conserved& start, Conserved& q, int e, double delta_t);
  void filter_subdomain(Conserved& q, int e);
  void shock_filter_subdomain(Conserved& q, int e);
  void dry_threshold(Conserved& q, int e);
  double euler_substep(Conserved& from, Conserved& to, Stage stage, double dt);
  void end_of_step();
  // Implicit k(div): u^n, Div u^n and the frozen k^n of the step's start; after the stages the
  // velocity correction of implicit_pressure.hpp.
  void freeze_earth_pressure();
  void correct_earth_pressure(double dt);
  double sum_outflow_rates() const;
  // Sum over subdomains (in order, each subdomain's nodes in order) of term(node).
  template <typename Term>
  double node_sum(Term term) const;

  // Configuration.
  Config config_;
  EarthPressure earth_pressure_;
  LglBasis basis_;
  int order_, n1_, n2_, sub_x_, sub_y_;
  double tan_delta_, h_dry_, eps_, beta_;
  bool needs_divergence_, constant_k_;
  double k_const_;

  // Operators: D, Filt, Filt^T ((N+1) x (N+1), column-major); tensor weights w_i w_j.
  Eigen::MatrixXd d_, filt_, filt_t_;
  std::vector<double> weights2_;
  std::vector<double> faces_x_, faces_y_;

  // Per-node geometry: coordinates, quadrature area, g sin(zeta), g cos(zeta), kappa.
  std::vector<double> x_, y_, area_, g_x_, g_z_, kappa_;

  // State and work arrays (sized once; advance() allocates nothing).
  Conserved state_, stage_a_, stage_b_, rate_, scratch_;
  std::vector<double> u_, v_, k_;               // of the sub-step's starting state
  std::vector<double> outflow_rate_;            // per subdomain, of the last L(q)
  std::vector<unsigned char> negative_;         // per subdomain: limiter met a negative mean
  std::vector<unsigned char> shocked_;          // per subdomain: the shock filter fired this step
  std::unique_ptr<ShockFilter> shock_filter_;   // null when off
  std::unique_ptr<SubcellIndicator> subcell_;   // null when off
  std::vector<double> sensor_;                  // per subdomain: the modal sensor of q^n
  std::vector<double> raw_blend_, blend_;       // per subdomain: alpha before / after smoothing
  std::vector<Flux> face_flux_;                 // per subdomain, face, node: F*_n (subcell only)
  std::vector<unsigned char> blended_;          // per subdomain: alpha > 0 in this step
  std::unique_ptr<ImplicitPressure> implicit_;  // null unless k(div) is implicit
  bool freeze_k_ = false;                       // the stages take k from k_frozen_
  // Per node, implicit k(div) only: u^n, v^n, Div u^n, k^n, |dk/d div|(div^n), A, the fixed
  // (near-dry) nodes, w = u** - u^n and the correction z.
  std::vector<double> u_n_, v_n_, div_n_, k_frozen_, slope_n_, a_, w_x_, w_y_, z_x_, z_y_;
  std::vector<unsigned char> fixed_;
  int pressure_iterations_ = 0;
  // Per interior face node: F*_n with n pointing from the lower (west / south) subdomain to the
  // upper one, and the two sides' physical fluxes along the axis.
  struct InterfaceFlux {
    Flux numerical, lower, upper;
  };
  std::vector<InterfaceFlux> interface_flux_;

  double time_ = 0;
  long steps_ = 0;
  double outflow_ = 0;
  long negative_means_ = 0;
  long shocked_count_ = 0;
  long blended_count_ = 0;
};

}  // namespace debris::shallow::smpm
