// Throughput of the HLLC finite-volume solver: cell updates per second, one full time step
// (both Heun stages, fluxes, k, friction) on a 1000 x 200 grid of the default flume with a
// wet dam-break state (physics/depth-integrated.md sections 5, 6). Argument: OpenMP threads.
#include <benchmark/benchmark.h>
#include <omp.h>

#include <cmath>

#include "debris/shallow/config.hpp"
#include "debris/shallow/fv/solver.hpp"
#include "debris/terrain/surface.hpp"

namespace {
using namespace debris;

shallow::Config flume_dam_break(int nx, int ny) {
  const double deg = M_PI / 180.0;
  shallow::Config c;
  c.surface = terrain::curved_flume(31.4 * deg, 0.40, 0.06);
  c.grid = {0, 1.08, 0, 0.18, nx, ny};
  c.internal_friction = 40 * deg;
  c.bed_friction = 29 * deg;
  c.earth_pressure.mode = shallow::EarthPressureMode::regularised;
  c.earth_pressure.divergence_scale = 0.086;
  c.dry_depth = 4.2e-7;
  c.initial_depth = [](double x, double) { return x < 0.3 ? 0.04 : 0.01; };  // wet everywhere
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
