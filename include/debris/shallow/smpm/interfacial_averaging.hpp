#pragma once
// Adaptive interfacial averaging of the SMPM (physics/depth-integrated.md section 4.3;
// Diamessis, Domaradzki & Hesthaven 2005). Option, off by default; not conservative.

namespace debris::shallow::smpm {

// The subdomain layout the averaging needs: degree, Sub_x x Sub_y, and h_dry.
struct InterfaceGrid {
  int order;
  int sub_x;
  int sub_y;
  double h_dry;
};

// The three conserved arrays (value-index order).
struct ConstFields {
  const double* h;
  const double* hu;
  const double* hv;
};
struct Fields {
  double* h;
  double* hu;
  double* hv;
};

// Copy subdomain e's values of one array.
void copy_subdomain(const InterfaceGrid& grid, const double* from, double* to, int e);

// Writes the averaged values of subdomain e's own interface nodes into `target`, reading the
// pre-averaging state `source` (a copy): at an interface pair (r1 | r2) with
// C0 = |h(r2) - h(r1)| / |h(r2) + h(r1)| > 0.01 (pairs dry on both sides skipped),
// q(r1) = q(r2) = 1/2 (q(r1 - 1) + q(r2 + 1)) for h, hu, hv; four-subdomain corners take the
// mean of their 8 nearest interior neighbours when C0 over the 4 copies exceeds 0.01. Every
// subdomain computes the shared values in the same order, so both copies agree bitwise and
// subdomains can run in parallel (each writes only its own nodes).
void average_interfaces(const InterfaceGrid& grid, ConstFields source, Fields target, int e);

}  // namespace debris::shallow::smpm
