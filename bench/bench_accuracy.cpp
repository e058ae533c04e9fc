// Accuracy per cost, SMPM against the HLLC finite-volume baseline (the figures):
// wall time to t_end against the error, (1) on the smooth standing wave of the convergence
// test (everywhere wet: SMPM converges spectrally), (2) on Ritter's dam break and (3) on the
// parabolic cap on an incline (wet/dry fronts limit both). One thread unless OMP_NUM_THREADS
// says otherwise. Prints three tables.
#include <chrono>
#include <cstdio>
#include <functional>
#include <memory>

#include "../tests/validation/analytic.hpp"
#include "../tests/validation/smpm_helpers.hpp"

namespace {

using namespace debris;
using namespace debris::test;
using Clock = std::chrono::steady_clock;

constexpr double wave_h0 = 0.1, wave_end = 0.1;

double wave_depth(double x, double y) {
  return wave_h0 * (1.0 + 0.1 * std::cos(M_PI * x) * std::cos(M_PI * y));
}

// Runs with each solver's own stable step and returns the wall seconds.
double timed_run(runtime::Simulation& s, double t_end) {
  const auto start = Clock::now();
  run_sim_to(s, t_end);
  return std::chrono::duration<double>(Clock::now() - start).count();
}

shallow::Config wave_base(int nx, int ny) {
  auto c = base_config(terrain::inclined_plane(0.0), 0, 1, 0, 1, nx, ny);
  c.dry_depth = 1e-5 * wave_h0;
  set_depth(c, wave_depth);
  return c;
}

void smooth_wave() {
  // Reference: N = 16 on 2 x 2 subdomains with a small fixed step (error far below 1e-8).
  auto ref_config = smpm_config(terrain::inclined_plane(0.0), 0, 1, 0, 1, 16, 2, 2);
  ref_config.dry_depth = 1e-5 * wave_h0;
  ref_config.smpm.filter_strength = 0;
  set_depth(ref_config, wave_depth);
  shallow::smpm::SpectralSolver ref(ref_config);
  run_fixed_dt(ref, wave_end, 2e-4);
  const SmpmSampler sample(ref);
  std::printf("smooth standing wave to t = %.1f s: L2(h)/h0 against SMPM N = 16\n", wave_end);
  std::printf("%-34s %10s %12s %12s\n", "run", "unknowns", "error", "wall (s)");
  for (int order : {4, 6, 8, 10, 12}) {
    auto c = smpm_config(terrain::inclined_plane(0.0), 0, 1, 0, 1, order, 2, 2);
    c.dry_depth = 1e-5 * wave_h0;
    c.smpm.filter_order = 16;  // the weakened filter of the convergence test
    set_depth(c, wave_depth);
    shallow::smpm::SpectralSolver s(c);
    const double wall = timed_run(s, wave_end);
    double sum = 0;
    for (long n = 0; n < s.node_count(); ++n) {
      const double d = s.depth()[n] - sample(ref.depth(), s.node_x()[n], s.node_y()[n]);
      sum += s.node_area()[n] * d * d;
    }
    std::printf("SMPM N = %-2d, 2 x 2 subdomains       %10ld %12.3e %12.4f\n", order,
                s.node_count(), std::sqrt(sum) / wave_h0, wall);
  }
  for (int n : {25, 50, 100, 200, 400}) {
    shallow::fv::FiniteVolumeSolver s(wave_base(n, n));
    const double wall = timed_run(s, wave_end);
    double sum = 0;
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const double d = s.depth()[j * n + i] - sample(ref.depth(), s.cell_x(i), s.cell_y(j));
        sum += s.dx() * s.dy() * d * d;
      }
    std::printf("HLLC %4d x %-4d cells               %10d %12.3e %12.4f\n", n, n, n * n,
                std::sqrt(sum) / wave_h0, wall);
  }
}

// Relative L1 error of h against the closed form exact(x), sampled at the solver's value
// locations x with their weights (areas or widths).
double relative_l1(const std::vector<double>& h, const std::vector<double>& x,
                   const std::vector<double>& weight, const std::function<double(double)>& exact) {
  double err = 0, norm = 0;
  for (size_t k = 0; k < h.size(); ++k) {
    const double e = exact(x[k]);
    err += weight[k] * std::abs(h[k] - e);
    norm += weight[k] * e;
  }
  return err / norm;
}

// Ritter's depth at t = 1 s for h0 = 1 m.
double ritter_exact(double x) { return ritter_depth(x, 1.0, 1.0); }

void ritter() {
  std::printf("\nRitter dam break, h0 = 1 m on [-10, 10] m, t = 1 s: relative L1(h)\n");
  std::printf("%-34s %10s %12s %12s\n", "run", "unknowns", "L1", "wall (s)");
  for (int sub : {10, 20, 40, 80}) {
    auto c = smpm_config(terrain::inclined_plane(0.0), -10, 10, 0, 1, 8, sub, 1);
    c.dry_depth = 1e-6;
    set_depth(c, [](double x, double) { return x < 0 ? 1.0 : 0.0; });
    shallow::smpm::SpectralSolver s(c);
    const double wall = timed_run(s, 1.0);
    std::printf("SMPM N = 8, %3d subdomains          %10ld %12.3e %12.4f\n", sub, s.node_count(),
                relative_l1(s.depth(), s.node_x(), s.node_area(), ritter_exact), wall);
  }
  for (int cells : {90, 180, 360, 720, 1440}) {
    auto c = base_config(terrain::inclined_plane(0.0), -10, 10, 0, 1, cells, 1);
    set_depth(c, [](double x, double) { return x < 0 ? 1.0 : 0.0; });
    shallow::fv::FiniteVolumeSolver s(c);
    const double wall = timed_run(s, 1.0);
    std::vector<double> x(cells), w(cells, s.dx());
    for (int i = 0; i < cells; ++i) x[i] = s.cell_x(i);
    std::printf("HLLC %5d cells                     %10d %12.3e %12.4f\n", cells, cells,
                relative_l1(s.depth(), x, w, ritter_exact), wall);
  }
}

// The parabolic cap at s = 2 (section 7.2): h = h_max (1 - ((x - x_c) / L)^2)_+, L = 2 L0.
double cap_exact(double x) {
  const double xi = (x - kCapCentre2) / (2 * kCapL0);
  return std::max(0.0, kCapDepth2 * (1.0 - xi * xi));
}

void parabolic_cap() {
  std::printf(
      "\nParabolic cap on a 35 degree incline to s = L/L0 = 2 (t = %.4f s): relative L1(h)\n",
      kCapTime2);
  std::printf("%-34s %10s %12s %12s\n", "run", "unknowns", "L1", "wall (s)");
  for (int sub : {29, 58, 116}) {
    shallow::smpm::SpectralSolver s(smpm_parabolic_cap(sub));
    const double wall = timed_run(s, kCapTime2);
    std::printf("SMPM N = 8, %3d subdomains          %10ld %12.3e %12.4f\n", sub, s.node_count(),
                relative_l1(s.depth(), s.node_x(), s.node_area(), cap_exact), wall);
  }
  for (int cells : {290, 580, 1160, 2320, 4640}) {
    shallow::fv::FiniteVolumeSolver s(fv_parabolic_cap(cells));
    const double wall = timed_run(s, kCapTime2);
    std::vector<double> x(cells), w(cells, s.dx());
    for (int i = 0; i < cells; ++i) x[i] = s.cell_x(i);
    std::printf("HLLC %5d cells                     %10d %12.3e %12.4f\n", cells, cells,
                relative_l1(s.depth(), x, w, cap_exact), wall);
  }
}

}  // namespace

int main() {
  smooth_wave();
  ritter();
  parabolic_cap();
  return 0;
}
