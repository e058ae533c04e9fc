// Structure-of-arrays particle storage (physics/sph-dem.md sections 2, 13).
#include "debris/sph/particles.hpp"

#include <cstddef>
#include <stdexcept>

namespace debris::sph {
namespace {

// Calls f(array) for every per-particle array of the set.
template <typename Set, typename F>
void for_each_particle_array(Set& s, F&& f) {
  for (auto* a :
       {&s.x, &s.y, &s.z, &s.vx, &s.vy, &s.vz, &s.ax, &s.ay, &s.az, &s.vx_n, &s.vy_n, &s.vz_n,
        &s.density, &s.density_n, &s.density_rate, &s.pressure, &s.sound_speed, &s.mass}) {
    f(*a);
  }
  f(s.cell);
  f(s.id);
  f(s.phase);
  f(s.material);
  f(s.flags);
}

template <typename Set, typename F>
void for_each_marker_array(Set& s, F&& f) {
  for (auto* a : {&s.x, &s.y, &s.z, &s.wall_vx, &s.wall_vy, &s.wall_vz, &s.ghost_vx, &s.ghost_vy,
                  &s.ghost_vz, &s.pressure, &s.density, &s.sound_speed, &s.volume}) {
    f(*a);
  }
  f(s.cell);
  f(s.wall);
}

template <typename T>
void permute_array(std::vector<T>& a, const std::vector<std::uint32_t>& order) {
  std::vector<T> sorted(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) sorted[k] = a[order[k]];
  a.swap(sorted);
}

template <typename T>
std::size_t capacity_bytes(const std::vector<T>& a) {
  return a.capacity() * sizeof(T);
}

}  // namespace

void ParticleSet::save(io::CheckpointWriter& out, const std::string& prefix) const {
  int k = 0;
  for_each_particle_array(*this, [&](const auto& a) { out.put(prefix + std::to_string(k++), a); });
  out.put(prefix + "arrays", k);
}

void ParticleSet::load(const io::CheckpointReader& in, const std::string& prefix) {
  int arrays = 0;
  for_each_particle_array(*this, [&](const auto&) { ++arrays; });
  if (in.value<int>(prefix + "arrays") != arrays)
    throw std::runtime_error("checkpoint: the particle set has another layout (another build)");
  int k = 0;
  for_each_particle_array(*this, [&](auto& a) { in.get(prefix + std::to_string(k++), a); });
  const std::size_t n = x.size();
  for_each_particle_array(*this, [&](const auto& a) {
    if (a.size() != n) throw std::runtime_error("checkpoint: particle arrays differ in size");
  });
}

void ParticleSet::resize(std::size_t n) {
  for_each_particle_array(*this, [n](auto& a) { a.resize(n); });
}

void ParticleSet::reserve(std::size_t n) {
  for_each_particle_array(*this, [n](auto& a) { a.reserve(n); });
}

void ParticleSet::shrink_to_fit() {
  for_each_particle_array(*this, [](auto& a) { a.shrink_to_fit(); });
}

std::size_t ParticleSet::add(double px, double py, double pz, double rho, double m, Phase p,
                             std::uint8_t material_index, std::uint32_t identity) {
  const std::size_t i = size();
  resize(i + 1);
  x[i] = px;
  y[i] = py;
  z[i] = pz;
  density[i] = density_n[i] = rho;
  mass[i] = m;
  phase[i] = p;
  material[i] = material_index;
  id[i] = identity;
  return i;
}

void ParticleSet::permute(const std::vector<std::uint32_t>& order) {
  for_each_particle_array(*this, [&](auto& a) { permute_array(a, order); });
}

std::size_t ParticleSet::remove_flagged() {
  const std::size_t n = size();
  std::vector<std::uint32_t> order;
  order.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (!(flags[i] & flag_remove)) order.push_back(static_cast<std::uint32_t>(i));
  }
  const std::size_t kept = order.size();
  if (kept == n) return 0;
  permute(order);
  return n - kept;
}

std::size_t ParticleSet::bytes() const {
  std::size_t b = 0;
  for_each_particle_array(*this, [&](auto& a) { b += capacity_bytes(a); });
  return b;
}

std::size_t MarkerSet::add(double px, double py, double pz, double v) {
  const std::size_t k = size();
  for_each_marker_array(*this, [k](auto& a) { a.resize(k + 1); });
  x[k] = px;
  y[k] = py;
  z[k] = pz;
  volume[k] = v;
  return k;
}

void MarkerSet::resize(std::size_t n) {
  for_each_marker_array(*this, [n](auto& a) { a.resize(n); });
}

void MarkerSet::shrink_to_fit() {
  for_each_marker_array(*this, [](auto& a) { a.shrink_to_fit(); });
}

void MarkerSet::permute(const std::vector<std::uint32_t>& order) {
  for_each_marker_array(*this, [&](auto& a) { permute_array(a, order); });
}

std::size_t MarkerSet::bytes() const {
  std::size_t b = 0;
  for_each_marker_array(*this, [&](auto& a) { b += capacity_bytes(a); });
  return b;
}

}  // namespace debris::sph
