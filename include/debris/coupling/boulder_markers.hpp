#pragma once
// The boundary markers of the DEM boulders (physics/sph-dem.md section 10.2, after the floating
// bodies of Canelas et al. 2016 with Adami extrapolation): lattice points inside each body,
// stored in its body frame, placed at its pose before every force evaluation, and the SPH loads
// on each body summed from the reactions on its markers.
#include <cstdint>
#include <vector>

#include "debris/dem/bodies.hpp"
#include "debris/sph/body_grids.hpp"
#include "debris/sph/fluid_forces.hpp"
#include "debris/sph/neighbour_grid.hpp"
#include "debris/sph/particles.hpp"
#include "debris/sph/walls.hpp"

namespace debris::coupling {

// The offsets from a sphere's centre of its markers: the points of the cubic lattice of spacing
// dx with a point at `lattice_point` (the fluid's lattice) that lie inside the sphere, less than
// `layers` dx below its surface (depths dx/2, 3dx/2, ... on average; section 10.2). The fluid
// takes the lattice points outside, so that the surface lies halfway between the two, at R on
// average. Empty when the sphere holds no lattice point.
std::vector<dem::Vec3> sphere_marker_offsets(const dem::Vec3& centre, double radius, double dx,
                                             int layers, const dem::Vec3& lattice_point);

// The pose and motion of one body at the instant its markers are placed; the accelerations
// are those of the last completed step (section 10.2).
struct BodyPose {
  dem::Vec3 position{}, velocity{}, angular_velocity{};
  dem::Vec3 acceleration{}, angular_acceleration{};
  dem::Quaternion orientation{1, 0, 0, 0};
};

class BoulderMarkers {
 public:
  // Adds the markers of body `body` (offsets in its body frame), each of volume dx^3.
  void add_body(std::uint32_t body, const std::vector<dem::Vec3>& offsets, double volume);

  std::size_t size() const { return body_.size(); }
  // Places every marker at its body's pose: x_k = X + Q r_k (wrapped along periodic axes),
  // v_k = V + w x Q r_k, a_k = A + alpha x Q r_k + w x (w x Q r_k) (section 10.2); then orders
  // them by body, and by cell of the body's own grid within it (sph::BodyGrids, O(M)), for
  // the fluid loop, which searches within `support` of groups of cells of `grid`.
  void place(const sph::GridGeometry& grid, const std::vector<BodyPose>& poses, double support);

  const sph::MarkerSet& markers() const { return placed_; }
  sph::MarkerSet& markers() { return placed_; }
  const sph::BodyGrids& grids() const { return grids_; }
  sph::MarkerAcceleration acceleration() const {
    return {acceleration_x_.data(), acceleration_y_.data(), acceleration_z_.data()};
  }
  // The placed markers for the fluid loop, with each one's body (of `bodies`) and world-frame
  // arm x_k - X_c = Q r_k, for the bodies' loads.
  sph::BodyMarkers for_fluid_loop(std::size_t bodies) const {
    return {&placed_, &grids_, placed_body_.data(), arm_.data(), bodies};
  }
  // Each body's centre at the last placement, wrapped into the grid along its periodic axes.
  const std::vector<dem::Vec3>& centres() const { return centres_; }
  // The largest marker speed |v_k| of the last placement.
  double max_speed() const { return max_speed_; }
  // F_B = sum_k f_k and T_B = sum_k (x_k - X_c) x f_k over each body's markers (section 10.1),
  // from the per-marker forces of sph::marker_reactions (placed order), summed in that order
  // (the loads of a state whose fluid loop did not reduce them).
  void body_loads(const std::vector<double>& force_x, const std::vector<double>& force_y,
                  const std::vector<double>& force_z, std::size_t bodies,
                  std::vector<dem::Vec3>& force, std::vector<dem::Vec3>& torque) const;
  std::size_t bytes() const;

 private:
  // In the order of add_body: the body and the body-frame offset of each marker.
  std::vector<std::uint32_t> body_;
  std::vector<dem::Vec3> offset_;
  std::vector<double> volume_;
  // In placed order (by body, and by cell of its grid): the markers, their grids, the index into
  // body_/offset_, the world-frame arm Q r_k, and the rigid acceleration.
  sph::MarkerSet placed_;
  sph::BodyGrids grids_;
  std::vector<std::uint32_t> source_, placed_body_;
  std::vector<dem::Vec3> arm_;
  std::vector<double> acceleration_x_, acceleration_y_, acceleration_z_;
  std::vector<dem::Vec3> centres_;
  double max_speed_ = 0;
};

}  // namespace debris::coupling
