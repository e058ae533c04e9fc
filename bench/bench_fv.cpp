// Throughput of the HLLC finite-volume solver: cell updates per second, one full time step
// (both Heun stages, fluxes, k, friction) on a 1000 x 200 grid of the default flume with a
// wet dam-break state (physics/depth-integrated.md sections 5, 6). Argument: OpenMP threads.
#include <benchmark/benchmark.h>
#include <omp.h>

#include <cmath>

#include "debris/shallow/config.hpp"
#include "debris/shallow/fv/solver.hpp"
#include "debris/terrain/surface.hpp"
#include "flume_state.hpp"

namespace {
using namespace debris;

shallow::Config flume_dam_break(int nx, int ny) {
  shallow::Config c = bench::wet_flume();
  c.grid.cells_x = nx;
  c.grid.cells_y = ny;
  return c;
}

void BM_FvStep(benchmark::State& state) {
  const int saved = omp_get_max_threads();
  omp_set_num_threads(static_cast<int>(state.range(0)));
  const int nx = 1000, ny = 200;
  shallow::fv::FiniteVolumeSolver solver(flume_dam_break(nx, ny));
  for (int n = 0; n < 20; ++n) solver.advance(solver.stable_time_step());  // develop the flow
  const double dt = solver.stable_time_step();
  for (auto _ : state) {
    solver.advance(dt);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(nx) * ny);
  state.counters["threads"] = static_cast<double>(state.range(0));
  omp_set_num_threads(saved);
}
BENCHMARK(BM_FvStep)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
