// Throughput of the SMPM solver (physics/depth-integrated.md sections 4, 9): nanoseconds per
// node per right-hand-side evaluation (ns/node = 1e9 / items_per_second) at N = 8 on the
// dissertation's 108 x 18 subdomains (157,464 nodes) of the default flume with a wet
// dam-break state and the regularised k, after a few steps; plus the end-of-step filter, the
// positivity limiter and one friction update per step, and one full SSP-RK(4,3) step.
// Arguments: OpenMP threads, and for the right-hand side and the step the subcell blending
// (1, the default; 0 off).
#include <benchmark/benchmark.h>
#include <omp.h>

#include <cmath>
#include <memory>

#include "debris/shallow/config.hpp"
#include "debris/shallow/smpm/solver.hpp"
#include "debris/terrain/surface.hpp"
#include "flume_state.hpp"

namespace {
using namespace debris;

shallow::Config flume_dam_break(bool subcell) {
  shallow::Config c = bench::wet_flume();
  c.smpm.subcell.enabled = subcell;
  c.smpm.order = 8;
  c.smpm.subdomains_x = 108;
  c.smpm.subdomains_y = 18;
  c.cfl = 0.5;
  return c;
}

// One developed solver per setting shared by all benchmarks (built and warmed up once).
shallow::smpm::SpectralSolver& solver(bool subcell) {
  static std::unique_ptr<shallow::smpm::SpectralSolver> s[2];
  if (!s[subcell]) {
    s[subcell] = std::make_unique<shallow::smpm::SpectralSolver>(flume_dam_break(subcell));
    for (int n = 0; n < 10; ++n) s[subcell]->advance(s[subcell]->stable_time_step());
  }
  return *s[subcell];
}

template <typename Work>
void run(benchmark::State& state, Work work) {
  const int saved = omp_get_max_threads();
  omp_set_num_threads(static_cast<int>(state.range(0)));
  const bool subcell = state.range(1) != 0;
  shallow::smpm::SpectralSolver& s = solver(subcell);
  for (auto _ : state) {
    work(s);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * s.node_count());
  state.counters["threads"] = static_cast<double>(state.range(0));
  state.counters["subcell"] = subcell;
  state.counters["blended"] = static_cast<double>(s.subcell_blended_count());
  omp_set_num_threads(saved);
}

void BM_SmpmRhs(benchmark::State& state) {
  run(state, [](shallow::smpm::SpectralSolver& s) { s.evaluate_rhs(); });
}
void BM_SmpmFilter(benchmark::State& state) {
  run(state, [](shallow::smpm::SpectralSolver& s) { s.filter_state(); });
}
void BM_SmpmLimiter(benchmark::State& state) {
  run(state, [](shallow::smpm::SpectralSolver& s) { s.limit_state(); });
}
void BM_SmpmFriction(benchmark::State& state) {
  run(state, [](shallow::smpm::SpectralSolver& s) { s.friction_update(1e-7); });
}
// One full step: 4 RHS + sub-step updates (limiter, friction, combination) + filter + limiter.
void BM_SmpmStep(benchmark::State& state) {
  const double dt = solver(state.range(1) != 0).stable_time_step();
  run(state, [dt](shallow::smpm::SpectralSolver& s) { s.advance(dt); });
}

// Threads 1 and 2 with the default subcell blending; threads_and_subcells adds it off.
void threads(benchmark::internal::Benchmark* b) {
  for (int t : {1, 2}) b->Args({t, 1});
}
void threads_and_subcells(benchmark::internal::Benchmark* b) {
  for (int subcell : {1, 0}) {
    for (int t : {1, 2}) b->Args({t, subcell});
  }
}

BENCHMARK(BM_SmpmRhs)->Apply(threads_and_subcells)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_SmpmFilter)->Apply(threads)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_SmpmLimiter)->Apply(threads)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_SmpmFriction)->Apply(threads)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_SmpmStep)->Apply(threads_and_subcells)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
