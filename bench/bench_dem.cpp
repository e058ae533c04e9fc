// The DEM chute of ../shared/bench/dem-chute, side by side with LAMMPS: 32,000 spheres (800
// frozen in the base), periodic in x and y, gravity 1 tilted 26 degrees along +x, Hooke
// contacts with tangential history (LJ units: d = 1, m = 1, g = 1), dt = 1e-4. Reads the
// settled state LAMMPS wrote (lmp_chute_settle.in), runs 1,000 warm-up steps, then times
// 5,000; prints sphere-steps per second with 1 and 2 threads.
// Usage: bench_dem chute_settled_lmp.data [timed_steps] [warm_steps]
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>

#include "debris/dem/system.hpp"

namespace {
using namespace debris::dem;

struct Chute {
  SphereSet spheres;
  Vec3 lower{}, upper{};
};

// The Atoms (id type diameter density x y z ...) and Velocities (id vx vy vz wx wy wz)
// sections of a LAMMPS data file of atom_style sphere; type 2 is the frozen base.
Chute read_lammps_data(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  Chute chute;
  std::map<long, std::size_t> index;
  std::string line, section;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    double a = 0, b = 0;
    std::string w1, w2;
    if (line.find("xlo xhi") != std::string::npos) {
      words >> chute.lower[0] >> chute.upper[0];
    } else if (line.find("ylo yhi") != std::string::npos) {
      words >> chute.lower[1] >> chute.upper[1];
    } else if (line.find("zlo zhi") != std::string::npos) {
      words >> chute.lower[2] >> chute.upper[2];
    } else if (line.rfind("Atoms", 0) == 0) {
      section = "atoms";
    } else if (line.rfind("Velocities", 0) == 0) {
      section = "velocities";
    } else if (!line.empty() && std::isalpha(static_cast<unsigned char>(line[0]))) {
      section.clear();
    } else if (section == "atoms") {
      long id = 0;
      int type = 0;
      Vec3 x{};
      if (!(words >> id >> type >> a >> b >> x[0] >> x[1] >> x[2])) continue;
      index[id] = chute.spheres.add(x, 0.5 * a, b, type == 2);
    } else if (section == "velocities") {
      long id = 0;
      Vec3 v{}, w{};
      if (!(words >> id >> v[0] >> v[1] >> v[2] >> w[0] >> w[1] >> w[2])) continue;
      const std::size_t i = index.at(id);
      if (!chute.spheres.fixed[i]) {
        chute.spheres.velocity[i] = v;
        chute.spheres.angular_velocity[i] = w;
      }
    }
  }
  if (chute.spheres.size() == 0) throw std::runtime_error("no atoms in " + path);
  return chute;
}

// gran/hooke/history 2000 NULL 50 50 0.5 1: K_n = 2000, K_t = 2/7 K_n, G = m_e gamma.
DemConfig chute_config(const Chute& c) {
  DemConfig config;
  const double tilt = 26.0 * std::numbers::pi / 180.0;
  config.gravity = {std::sin(tilt), 0, -std::cos(tilt)};
  config.normal_stiffness = 2000;
  config.normal_damping_rate = 50;
  config.tangential_damping_rate = 50;
  config.tangential_ratio = 2.0 / 7.0;
  config.rolling_ratio = 0;
  config.friction = 0.5;
  config.skin = 0.1;
  config.periodic = {true, true, false};
  config.box_lower = c.lower;
  config.box_upper = c.upper;
  return config;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: bench_dem chute_settled_lmp.data [timed_steps] [warm_steps]\n");
    return 2;
  }
  const long timed = argc > 2 ? std::atol(argv[2]) : 5000;
  const long warm = argc > 3 ? std::atol(argv[3]) : 1000;
  const Chute chute = read_lammps_data(argv[1]);
  const int max_threads = omp_get_max_threads();
  for (int threads : {1, 2}) {
    if (threads > max_threads && threads > 1) break;
    omp_set_num_threads(threads);
    DemSystem d(chute_config(chute), chute.spheres, {});
    const double dt = 1e-4;
    for (long k = 0; k < warm; ++k) d.advance(dt);
    const long builds0 = d.pair_list_builds();
    const auto start = std::chrono::steady_clock::now();
    for (long k = 0; k < timed; ++k) d.advance(dt);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double rate = static_cast<double>(d.spheres().size()) * timed / seconds;
    std::printf(
        "debris DEM chute, %d thread(s): %zu spheres, %ld timed steps in %.2f s: %.3e "
        "sphere-steps/s; %.2f contacts per sphere, %ld pair-list builds, kinetic energy %.1f\n",
        threads, d.spheres().size(), timed, seconds, rate,
        2.0 * d.contact_count() / d.spheres().size(), d.pair_list_builds() - builds0,
        d.kinetic_energy());
    std::fflush(stdout);
  }
  omp_set_num_threads(max_threads);
  return 0;
}
