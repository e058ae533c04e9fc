// Throughput of the SPH fluid solver (physics/sph-dem.md section 13): a 3D dam-break block at
// h/dx = 1.3 (Wendland C2) in a tank with Adami walls, with about 1e5 and 1e6 fluid particles.
// Reports pair interactions per second (PIPS: ordered interacting pairs of one force
// evaluation, fluid-fluid and fluid-marker, over its wall time; PIPS_loop: over the wall time
// of the interaction loop alone, without the pressure update and the extrapolation to the
// markers), particle-steps per second of
// the full symplectic step, and bytes per particle. Arguments: particles (thousands), threads.
// BM_StepBoulders adds 100 free DEM boulders (diameter 10 dx) in the water column: the cost
// they add to a step (physics/sph-dem.md section 10; issue 5: under 5% at 1e6 particles).
#include <benchmark/benchmark.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <vector>

#include "debris/sph/geometry.hpp"
#include "debris/sph/solver.hpp"

namespace {
using namespace debris::sph;

// A block of n x n x 2n particles (the Koshizuka-Oka aspect ratio, 2n tall) against the x-
// wall of a tank 4 block widths long, one block wide, a little above twice as high.
std::unique_ptr<ParticleSolver> dam_break(long thousands, bool boulders = false) {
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
  Boulders b;
  if (boulders) {
    // 5 x 5 x 4 granite spheres of radius 5 dx on a lattice through the column, the tank's
    // five faces as their walls.
    for (int k = 0; k < 4; ++k)
      for (int j = 0; j < 5; ++j)
        for (int i = 0; i < 5; ++i)
          b.spheres.add({(i + 0.5) * width / 5, (j + 0.5) * width / 5, (k + 0.5) * height / 4},
                        5 * dx, 2650);
    b.walls.planes = {{{0, 0, 0}, {0, 0, 1}},
                      {{0, 0, 0}, {1, 0, 0}},
                      {{4 * width, 0, 0}, {-1, 0, 0}},
                      {{0, 0, 0}, {0, 1, 0}},
                      {{0, width, 0}, {0, -1, 0}}};
    b.contacts.impact_speed = 2 * std::sqrt(9.81 * height);
    b.lattice_point = {0.5 * dx, 0.5 * dx, 0.5 * dx};
  }
  auto s = std::make_unique<ParticleSolver>(c, std::move(fluid), std::move(markers), std::move(b));
  for (int k = 0; k < 20; ++k) s->advance(s->stable_time_step());  // the column starts to fall
  return s;
}

ParticleSolver& solver(long thousands, bool boulders = false) {
  static std::map<std::pair<long, bool>, std::unique_ptr<ParticleSolver>> cache;
  auto& s = cache[{thousands, boulders}];
  if (!s) s = dam_break(thousands, boulders);
  return *s;
}

void set_counters(benchmark::State& state, const ParticleSolver& s) {
  state.counters["threads"] = static_cast<double>(state.range(1));
  state.counters["particles"] = static_cast<double>(s.fluid().size());
  state.counters["neighbours"] = static_cast<double>(s.last_pair_count()) / s.fluid().size();
  state.counters["bytes_per_particle"] = static_cast<double>(s.bytes()) / s.fluid().size();
}

void force_evaluation(benchmark::State& state, bool boulders) {
  omp_set_num_threads(static_cast<int>(state.range(1)));
  ParticleSolver& s = solver(state.range(0), boulders);
  long pairs = 0;
  double loop_seconds = 0;
  for (auto _ : state) {
    s.evaluate_forces(boulders);  // with the boulders' loads, as a step's half step has them
    if (boulders) benchmark::DoNotOptimize(s.boulder_sph_force().data());
    pairs += s.last_pair_count();
    loop_seconds += s.last_interaction_seconds();
  }
  // Over the whole evaluation, and over the fluid interaction loop alone (the figure).
  state.counters["PIPS"] =
      benchmark::Counter(static_cast<double>(pairs), benchmark::Counter::kIsRate);
  state.counters["PIPS_loop"] = static_cast<double>(pairs) / loop_seconds;
  set_counters(state, s);
}

void BM_ForceEvaluation(benchmark::State& state) { force_evaluation(state, false); }
// One force evaluation with the 100 boulders' markers (extrapolation, pairs, reactions).
void BM_ForceEvaluationBoulders(benchmark::State& state) { force_evaluation(state, true); }

void BM_Step(benchmark::State& state) {
  omp_set_num_threads(static_cast<int>(state.range(1)));
  ParticleSolver& s = solver(state.range(0));
  for (auto _ : state) s.advance(s.stable_time_step());
  state.SetItemsProcessed(state.iterations() * static_cast<long>(s.fluid().size()));
  set_counters(state, s);
}

// The same step with 100 boulders; compare its time per step with BM_Step's (the boulders
// displace 5% of the fluid: steps per second, not particle-steps, is the figure).
void BM_StepBoulders(benchmark::State& state) {
  omp_set_num_threads(static_cast<int>(state.range(1)));
  ParticleSolver& s = solver(state.range(0), true);
  for (auto _ : state) s.advance(s.stable_time_step());
  state.SetItemsProcessed(state.iterations() * static_cast<long>(s.fluid().size()));
  set_counters(state, s);
  state.counters["boulder_markers"] = static_cast<double>(s.boulder_markers().size());
  state.counters["dem_steps_per_step"] =
      static_cast<double>(s.dem_step_count()) / static_cast<double>(s.step_count());
}

// The boulders' cost measured side by side: each iteration steps the solver without boulders
// and the one with them, timing each, so that both see the same machine state (a VM's speed
// drifts by tens of percent between runs), the two in turn first so that a drift within an
// iteration cancels over two. overhead = sum(with) / sum(without) - 1; overhead_median, the
// median over the iterations of with / without - 1, is robust to the other tenants' spikes.
void BM_BoulderOverhead(benchmark::State& state) {
  omp_set_num_threads(static_cast<int>(state.range(1)));
  ParticleSolver& plain = solver(state.range(0), false);
  ParticleSolver& with = solver(state.range(0), true);
  using Clock = std::chrono::steady_clock;
  const auto timed_step = [](ParticleSolver& s) {
    const auto t0 = Clock::now();
    s.advance(s.stable_time_step());
    return std::chrono::duration<double>(Clock::now() - t0).count();
  };
  double without_s = 0, with_s = 0;
  std::vector<double> ratios;
  for (auto _ : state) {
    const bool plain_first = ratios.size() % 2 == 0;
    const double a = timed_step(plain_first ? plain : with);
    const double b = timed_step(plain_first ? with : plain);
    const double t_without = plain_first ? a : b, t_with = plain_first ? b : a;
    without_s += t_without;
    with_s += t_with;
    ratios.push_back(t_with / t_without);
  }
  std::sort(ratios.begin(), ratios.end());
  const std::size_t m = ratios.size();
  const double median = m % 2 ? ratios[m / 2] : 0.5 * (ratios[m / 2 - 1] + ratios[m / 2]);
  const double n = static_cast<double>(state.iterations());
  state.counters["step_s_without"] = without_s / n;
  state.counters["step_s_with"] = with_s / n;
  state.counters["overhead"] = with_s / without_s - 1;
  state.counters["overhead_median"] = median - 1;
  state.counters["threads"] = static_cast<double>(state.range(1));
  state.counters["boulder_markers"] = static_cast<double>(with.boulder_markers().size());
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
BENCHMARK(BM_ForceEvaluationBoulders)->Apply(dam_break_sizes);
BENCHMARK(BM_Step)->Apply(dam_break_sizes);
BENCHMARK(BM_StepBoulders)->Apply(dam_break_sizes);
// 30 pairs of steps: the per-step ratios spread by several percent on a shared machine.
BENCHMARK(BM_BoulderOverhead)
    ->Args({1000, 1})
    ->Args({1000, 2})
    ->Iterations(30)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_MAIN();
