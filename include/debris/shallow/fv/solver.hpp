#pragma once
// Cell-centred HLLC finite-volume solver for the Savage–Hutter equations
// (physics/depth-integrated.md sections 1-3 and 5): MUSCL reconstruction, hydrostatic
// reconstruction for bed elevations (Audusse et al. 2004), limited Coulomb friction and
// SSP-RK2 (Heun) time stepping.
#include <memory>
#include <string>
#include <vector>

#include "debris/runtime/simulation.hpp"
#include "debris/shallow/config.hpp"
#include "debris/shallow/earth_pressure.hpp"
#include "debris/shallow/fv/implicit_pressure.hpp"

namespace debris::shallow::fv {

class FiniteVolumeSolver final : public runtime::Simulation {
 public:
  // Throws std::invalid_argument for an inconsistent configuration.
  explicit FiniteVolumeSolver(const Config& config);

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
  int cells_x() const { return nx_; }
  int cells_y() const { return ny_; }
  double dx() const { return dx_; }
  double dy() const { return dy_; }
  double cell_x(int i) const { return x_min_ + (i + 0.5) * dx_; }
  double cell_y(int j) const { return y_min_ + (j + 0.5) * dy_; }
  // Conserved state, cell values row-major with x fastest (index j * cells_x + i).
  const std::vector<double>& depth() const { return state_.h; }
  const std::vector<double>& momentum_x() const { return state_.hu; }
  const std::vector<double>& momentum_y() const { return state_.hv; }
  // Replace the state (an initial velocity, a restored checkpoint); sizes must match.
  void set_state(const std::vector<double>& h, const std::vector<double>& hu,
                 const std::vector<double>& hv);
  // Volume inside (m^3) and volume that has left through outflow boundaries (m^3).
  double volume() const;
  double outflow_volume() const { return outflow_; }
  const EarthPressure& earth_pressure() const { return earth_pressure_; }
  // Whether k(div) is treated linearly implicitly (fv/implicit_pressure.hpp), and the conjugate
  // gradient iterations of the last step's correction.
  bool implicit_earth_pressure() const { return implicit_ != nullptr; }
  int pressure_iterations() const { return pressure_iterations_; }

 private:
  struct Conserved {
    std::vector<double> h, hu, hv;
  };
  // Half increments (face value = cell value +/- slope) of the reconstructed variables.
  struct Slopes {
    std::vector<double> h, eta, u, v;
  };
  // Fluxes through the faces normal to one axis. The normal momentum flux differs on the two
  // sides by the hydrostatic-reconstruction correction (Audusse et al. 2004).
  struct FaceFluxes {
    std::vector<double> mass, normal_minus, normal_plus, tangential;
  };
  // Reconstructed values on one side of a face.
  struct Side {
    double h, b, u, v, k;
  };
  enum class Axis { x, y };
  enum class Stage { first, final };

  int cell(int i, int j) const { return j * nx_ + i; }
  Side side(const Conserved& q, const Slopes& s, int c, double sign) const;
  static Side ghost(Side inner, BoundaryType type, Axis axis);
  void face_flux(const Side& lo, const Side& hi, double g_z, Axis axis, bool wall, bool no_slip,
                 FaceFluxes& out, int f) const;

  // One evaluation of the flux part of L(q); each function is a worksharing loop meant to
  // run inside one parallel region.
  void compute_primitives(const Conserved& q);
  template <Limiter L>
  void compute_slopes_and_k(const Conserved& q);
  void compute_x_fluxes(const Conserved& q);
  void compute_y_fluxes(const Conserved& q);
  template <Stage S>
  void update_cells(const Conserved& from, Conserved& to, double dt);
  double boundary_outflow_rate() const;
  double bed_source(const Conserved& q, const Slopes& s, int c, double inv_d) const;
  template <Stage S>
  double substep(const Conserved& from, Conserved& to, double dt);
  // The implicit k(div): the chord about div = 0 frozen from q^n for the stages, then the
  // velocity correction after them (fv/implicit_pressure.hpp).
  void freeze_earth_pressure();
  void correct_earth_pressure(double dt);

  // Configuration.
  Config config_;
  EarthPressure earth_pressure_;
  int nx_, ny_;
  double x_min_, y_min_, dx_, dy_;
  double tan_delta_, h_dry_, beta_;
  bool has_bed_ = false;

  // Per-cell geometry: g sin(zeta), g cos(zeta), kappa, bed elevation b; g_z on the faces.
  std::vector<double> g_x_, g_z_, kappa_, bed_, g_z_xface_, g_z_yface_;

  // State and work arrays (sized once; advance() allocates nothing).
  Conserved state_, stage_;
  std::vector<double> u_, v_, eta_, k_;
  std::vector<unsigned char> wet_;
  Slopes slope_x_, slope_y_;
  FaceFluxes flux_x_, flux_y_;
  std::vector<double> rate_h_, rate_hu_, rate_hv_, impulse_;  // stage-1 L(q^n) and Pi^n

  // The implicit k(div): its solver (null when explicit), k^n - c^n div^n for the stages
  // (k_frozen_), c^n (slope_n_), A, u**, z and the dry cells held fixed.
  std::unique_ptr<ImplicitPressure> implicit_;
  bool freeze_k_ = false;
  std::vector<double> div_n_, k_frozen_, slope_n_, a_, w_x_, w_y_, z_x_, z_y_;
  std::vector<unsigned char> fixed_;
  int pressure_iterations_ = 0;
  double time_ = 0;
  long steps_ = 0;
  double outflow_ = 0;
};

}  // namespace debris::shallow::fv
