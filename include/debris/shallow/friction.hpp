#pragma once
// Coulomb basal friction as a limited update (physics/depth-integrated.md section 3).

namespace debris::shallow {

struct Momentum {
  double hu = 0;
  double hv = 0;
};

// Basal impulse per unit area of one sub-step, Pi = Delta tan(delta) N_b(q_s) (section 3).
double friction_impulse(double delta_t, double tan_delta, double normal_stress);

// Limited update of the momentum m* = (hu*, hv*) after the flux and driving-source update
// (after Bouchut 2004; section 3): m = 0 if h* < h_dry or |m*| <= Pi, else m* (1 - Pi/|m*|).
// Slows along m*, never reverses it, and leaves a sub-threshold mass exactly at rest.
Momentum coulomb_limited(double h, Momentum m, double impulse, double h_dry);

}  // namespace debris::shallow
