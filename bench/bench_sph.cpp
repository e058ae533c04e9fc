// Throughput of the SPH fluid solver (physics/sph-dem.md section 13): a 3D dam-break block at
// h/dx = 1.3 (Wendland C2) in a tank with Adami walls, with about 1e5 and 1e6 fluid particles.
// Reports pair interactions per second (PIPS: ordered interacting pairs of one force
// evaluation, fluid-fluid and fluid-marker, over its wall time), particle-steps per second of
// the full symplectic step, and bytes per particle. Arguments: particles (thousands), threads.
#include <benchmark/benchmark.h>
#include <omp.h>

#include <cmath>
#include <map>
#include <memory>

#include "debris/sph/geometry.hpp"
#include "debris/sph/solver.hpp"

namespace {
using namespace debris::sph;

// A block of n x n x 2n particles (the Koshizuka-Oka aspect ratio, 2n tall) against the x-
// wall of a tank 4 block widths long, one block wide, a little above twice as high.
std::unique_ptr<ParticleSolver> dam_break(long thousands) {
  const int n = static_cast<int>(std::lround(std::cbrt(thousands * 1000.0 / 2.0)));
  const double dx = 0.146 / n, width = n * dx, height = 2 * n * dx;
  Config c;
  c.spacing = dx;
  c.fluid.sound_speed = 20.0 * std::sqrt(9.81 * height);  // c_0 >= 20 sqrt(g H) (section 4.2)
  c.fluid.viscosity = 1e-3;
  c.domain = {{0, 0, 0}, {4 * width, width, 1.5 * height}};
  const TaitEquation eos(c.fluid.reference_density, c.fluid.sound_speed);
  ParticleSet fluid;
  MarkerSet markers;
  std::uint32_t id = 0;
  fill_block(fluid, {{0, 0, 0}, {width, width, height}}, dx, eos, -9.81, true, 0, id);
  add_box_walls(markers, c.domain, {true, true, true, true, true, false}, dx, 3);
  auto s = std::make_unique<ParticleSolver>(c, std::move(fluid), std::move(markers));
  for (int k = 0; k < 20; ++k) s->advance(s->stable_time_step());  // the column starts to fall
  return s;
}

ParticleSolver& solver(long thousands) {
  static std::map<long, std::unique_ptr<ParticleSolver>> cache;
  auto& s = cache[thousands];
  if (!s) s = dam_break(thousands);
  return *s;
}

void set_counters(benchmark::State& state, const ParticleSolver& s) {
  state.counters["threads"] = static_cast<double>(state.range(1));
  state.counters["particles"] = static_cast<double>(s.fluid().size());
  state.counters["neighbours"] = static_cast<double>(s.last_pair_count()) / s.fluid().size();
  state.counters["bytes_per_particle"] = static_cast<double>(s.bytes()) / s.fluid().size();
}

void BM_ForceEvaluation(benchmark::State& state) {
  omp_set_num_threads(static_cast<int>(state.range(1)));
  ParticleSolver& s = solver(state.range(0));
  long pairs = 0;
  for (auto _ : state) {
    s.evaluate_forces();
    pairs += s.last_pair_count();
  }
  state.counters["PIPS"] =
      benchmark::Counter(static_cast<double>(pairs), benchmark::Counter::kIsRate);
  set_counters(state, s);
}

void BM_Step(benchmark::State& state) {
  omp_set_num_threads(static_cast<int>(state.range(1)));
  ParticleSolver& s = solver(state.range(0));
  for (auto _ : state) s.advance(s.stable_time_step());
  state.SetItemsProcessed(state.iterations() * static_cast<long>(s.fluid().size()));
  set_counters(state, s);
}

}  // namespace

// About 1e5 and 1e6 particles (thousands), on 1 and 2 threads.
void dam_break_sizes(benchmark::internal::Benchmark* b) {
  for (int thousands : {100, 1000}) {
    for (int threads : {1, 2}) b->Args({thousands, threads});
  }
  b->Unit(benchmark::kMillisecond)->UseRealTime();
}

BENCHMARK(BM_ForceEvaluation)->Apply(dam_break_sizes);
BENCHMARK(BM_Step)->Apply(dam_break_sizes);
BENCHMARK_MAIN();
