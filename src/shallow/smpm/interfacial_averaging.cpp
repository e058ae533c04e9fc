// Adaptive interfacial averaging (physics/depth-integrated.md section 4.3; Diamessis,
// Domaradzki & Hesthaven 2005).
#include "debris/shallow/smpm/interfacial_averaging.hpp"

#include <algorithm>
#include <cmath>

namespace debris::shallow::smpm {
namespace {

constexpr double kJumpThreshold = 0.01;  // C0 > 0.01 (section 4.3)

long node(const InterfaceGrid& g, int e, int i, int j) {
  const long n1 = g.order + 1;
  return (static_cast<long>(e) * n1 + j) * n1 + i;
}

// Is the jump between the copies of an interface node large enough to average?
// Copies dry on every side are left alone (project rule, section 4.3).
bool needs_averaging(const double* h, const long* copies, int count, double h_dry) {
  double lo = h[copies[0]], hi = lo;
  for (int c = 1; c < count; ++c) {
    lo = std::min(lo, h[copies[c]]);
    hi = std::max(hi, h[copies[c]]);
  }
  if (hi < h_dry) return false;
  const double sum = std::abs(hi + lo);
  return sum > 0 && (hi - lo) / sum > kJumpThreshold;  // C0 = |q2 - q1| / |q2 + q1|
}

// Mean of `count` neighbour values, summed in the given (canonical) order.
void write_mean(ConstFields s, Fields t, long target, const long* neighbours, int count) {
  double h = 0, hu = 0, hv = 0;
  for (int c = 0; c < count; ++c) {
    h += s.h[neighbours[c]];
    hu += s.hu[neighbours[c]];
    hv += s.hv[neighbours[c]];
  }
  t.h[target] = h / count;
  t.hu[target] = hu / count;
  t.hv[target] = hv / count;
}

// The pair rule across a face normal to x (axis 0) or y (axis 1): own node (i, j) of e and its
// coincident node in neighbour e2, each with its interior neighbour along the normal.
void average_pair(const InterfaceGrid& g, ConstFields s, Fields t, int e, int e2, int i, int j,
                  int axis) {
  const int n = g.order;
  const int i2 = axis == 0 ? n - i : i, j2 = axis == 1 ? n - j : j;  // coincident node in e2
  const long r1 = node(g, e, i, j), r2 = node(g, e2, i2, j2);
  const long copies[2] = {r1, r2};
  if (!needs_averaging(s.h, copies, 2, g.h_dry)) return;
  const auto inward = [&](int a) { return a == 0 ? 1 : n - 1; };
  const long in1 = axis == 0 ? node(g, e, inward(i), j) : node(g, e, i, inward(j));
  const long in2 = axis == 0 ? node(g, e2, inward(i2), j2) : node(g, e2, i2, inward(j2));
  // Canonical order (lower subdomain first) so both sides get the same bits.
  const long neighbours[2] = {e < e2 ? in1 : in2, e < e2 ? in2 : in1};
  write_mean(s, t, r1, neighbours, 2);  // q(r1) = q(r2) = 1/2 (q(r1-1) + q(r2+1))
}

// The corner rule: the node shared by the four subdomains around a vertex.
void average_corner(const InterfaceGrid& g, ConstFields s, Fields t, int e, int i, int j) {
  const int n = g.order;
  const int dx = i == 0 ? -1 : 1, dy = j == 0 ? -g.sub_x : g.sub_x;
  int subs[4] = {e, e + dx, e + dy, e + dx + dy};
  std::sort(subs, subs + 4);  // SW, SE, NW, NE
  long copies[4], neighbours[8];
  for (int c = 0; c < 4; ++c) {
    // The vertex is (ic, jc) in subdomain subs[c]: SW owns it as (N, N), NE as (0, 0), ...
    const int ic = c % 2 == 0 ? n : 0, jc = c < 2 ? n : 0;
    copies[c] = node(g, subs[c], ic, jc);
    neighbours[2 * c] = node(g, subs[c], ic == 0 ? 1 : n - 1, jc);
    neighbours[2 * c + 1] = node(g, subs[c], ic, jc == 0 ? 1 : n - 1);
  }
  if (!needs_averaging(s.h, copies, 4, g.h_dry)) return;
  write_mean(s, t, node(g, e, i, j), neighbours, 8);
}

}  // namespace

void copy_subdomain(const InterfaceGrid& grid, const double* from, double* to, int e) {
  const long n2 = static_cast<long>(grid.order + 1) * (grid.order + 1);
  std::copy(from + e * n2, from + (e + 1) * n2, to + e * n2);
}

void average_interfaces(const InterfaceGrid& g, ConstFields s, Fields t, int e) {
  const int n = g.order, ex = e % g.sub_x, ey = e / g.sub_x;
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) {
      if (i != 0 && i != n && j != 0 && j != n) continue;  // interior node
      // Neighbours across the x face and the y face this node lies on (-1 if none).
      const int nx = i == 0 ? (ex > 0 ? e - 1 : -1) : i == n ? (ex < g.sub_x - 1 ? e + 1 : -1) : -1;
      const int ny = j == 0   ? (ey > 0 ? e - g.sub_x : -1)
                     : j == n ? (ey < g.sub_y - 1 ? e + g.sub_x : -1)
                              : -1;
      if (nx >= 0 && ny >= 0) {
        average_corner(g, s, t, e, i, j);
      } else if (nx >= 0) {
        average_pair(g, s, t, e, nx, i, j, 0);
      } else if (ny >= 0) {
        average_pair(g, s, t, e, ny, i, j, 1);
      }
    }
  }
}

}  // namespace debris::shallow::smpm
