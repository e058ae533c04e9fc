// The DEM system: spheres dropped into a box of plane walls settle into a pile at rest, with
// no energy gained on the way (physics/sph-dem.md sections 9.2-9.4; issue 5's DEM checks).
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "debris/dem/bodies.hpp"
#include "debris/dem/contact_geometry.hpp"
#include "debris/dem/system.hpp"
#include "debris/dem/terrain_mesh.hpp"

namespace {
using namespace debris::dem;

constexpr double kRadius = 0.05, kDensity = 2650, kBox = 0.4;

DemSystem box_of_spheres(int per_side, NormalModel model, double rolling_ratio = 0.12) {
  SphereSet s;
  for (int k = 0; k < per_side; ++k) {
    for (int j = 0; j < per_side; ++j) {
      for (int i = 0; i < per_side; ++i) {
        // A lattice of 0.12 m with a fixed, deterministic jitter so that the pile is not a stack.
        const double jx = 0.01 * std::sin(1.3 * (i + 2 * j + 3 * k));
        const double jy = 0.01 * std::cos(0.7 * (3 * i + j + 2 * k));
        s.add({0.08 + 0.12 * i + jx, 0.08 + 0.12 * j + jy, 0.1 + 0.12 * k}, kRadius, kDensity);
      }
    }
  }
  DemConfig c;
  const double m = s.mass[0], impact = std::sqrt(2 * 9.81 * 0.5);
  c.model = model;
  c.normal_stiffness = 0.5 * m * std::pow(impact / (0.01 * 0.5 * kRadius), 2);  // section 9.2
  c.young_modulus = 5e7;  // Hertz: a soft rock analogue, peak overlap ~1 % of R*
  c.impact_speed = impact;
  c.restitution = 0.5;
  c.friction = 0.4;
  c.rolling_ratio = rolling_ratio;
  const std::vector<PlaneWall> walls = {{{0, 0, 0}, {0, 0, 1}},
                                        {{0, 0, 0}, {1, 0, 0}},
                                        {{kBox, 0, 0}, {-1, 0, 0}},
                                        {{0, 0, 0}, {0, 1, 0}},
                                        {{0, kBox, 0}, {0, -1, 0}}};
  return DemSystem(c, std::move(s), walls);
}

// Linear with rolling resistance, Hertz-Mindlin, and linear without rolling resistance (its
// sphere pairs through the contact blocks).
TEST(DemSystem, APileComesToRestWithNoEnergyGain) {
  for (const auto& [model, rolling] :
       {std::pair{NormalModel::linear, 0.12}, std::pair{NormalModel::hertz, 0.12},
        std::pair{NormalModel::linear, 0.0}}) {
    SCOPED_TRACE(int(model) + 10 * rolling);
    DemSystem d = box_of_spheres(3, model, rolling);
    const double dt = d.stable_time_step();
    const double e0 = d.kinetic_energy() + d.potential_energy() + d.elastic_energy();
    const double scale = d.potential_energy();  // m g z summed: the energy that can be released
    // Energy = kinetic + potential + the springs'. Its largest rise above the lowest value so
    // far: damping and sliding only remove energy, velocity Verlet adds none beyond round-off
    // here (measured 2e-10 J linear, 2e-13 J Hertz-Mindlin, of 81 J). A tangential history
    // that stored more than the Coulomb limit showed here as 0.2 J.
    double lowest = e0, worst_rise = 0, e = e0;
    long steps = 0;
    while (d.time() < 1.5) {
      d.advance(dt);
      ++steps;
      e = d.kinetic_energy() + d.potential_energy() + d.elastic_energy();
      lowest = std::min(lowest, e);
      worst_rise = std::max(worst_rise, e - lowest);
    }
    double deepest = 1;
    for (std::size_t i = 0; i < d.spheres().size(); ++i) {
      deepest = std::min(deepest, d.spheres().position[i][2] - kRadius);
    }
    std::printf(
        "DEM pile (%s, rolling %.2f): %zu spheres, %ld steps of %.2e s, %ld contacts, kinetic %.2e "
        "J, energy "
        "%.4f -> %.4f J, largest rise above the lowest so far %.2e J\n",
        model == NormalModel::hertz ? "Hertz-Mindlin" : "linear", rolling, d.spheres().size(),
        steps, dt, d.contact_count(), d.kinetic_energy(), e0, e, worst_rise);
    EXPECT_LT(d.kinetic_energy(), 1e-5 * scale);  // at rest (Hertz: 1.7e-5 J of 81 J)
    EXPECT_LT(e, e0 - 0.1 * scale);               // it fell and dissipated
    EXPECT_LE(worst_rise, 1e-9 * scale);
    EXPECT_GT(deepest, -0.02 * kRadius);  // overlaps of about 1 % of R at most
    EXPECT_GE(d.contact_count(), static_cast<long>(d.spheres().size()));  // a connected pile
  }
}

// Without a stiffness the linear contact takes section 9.2's default, K_n = m_e (v_imp /
// (0.01 R*))^2: an elastic head-on impact at v_imp then peaks at an overlap of 1% of R*
// (v_imp sqrt(m_e / K_n)), to the time-stepping error of dt = 0.1 sqrt(m / K_n) (2%).
TEST(DemSystem, DefaultStiffnessLimitsTheOverlapToOnePercentOfTheRadius) {
  SphereSet s;
  s.add({-kRadius - 1e-4, 0, 0}, kRadius, kDensity);
  s.add({kRadius + 1e-4, 0, 0}, kRadius, kDensity);
  const double impact = 2.0;
  s.velocity[0] = {0.5 * impact, 0, 0};
  s.velocity[1] = {-0.5 * impact, 0, 0};
  DemConfig c;
  c.gravity = {0, 0, 0};
  c.impact_speed = impact;
  c.restitution = 1;
  DemSystem d(c, std::move(s), {});
  const double r_e = 0.5 * kRadius, m_e = 0.5 * d.spheres().mass[0];
  EXPECT_NEAR(d.normal_stiffness(), m_e * std::pow(impact / (0.01 * r_e), 2),
              1e-12 * d.normal_stiffness());
  double deepest = 0;
  for (int k = 0; k < 200; ++k) {
    d.advance(d.stable_time_step());
    const double gap = d.spheres().position[1][0] - d.spheres().position[0][0] - 2 * kRadius;
    deepest = std::max(deepest, -gap);
  }
  EXPECT_NEAR(deepest, 0.01 * r_e, 0.02 * 0.01 * r_e);
  EXPECT_LT(d.spheres().velocity[0][0], 0);  // it bounced
}

TEST(DemSystem, RejectsAbsurdParameters) {
  DemConfig c;
  c.normal_stiffness = -1;
  EXPECT_THROW(DemSystem(c, SphereSet{}, {}), std::invalid_argument);
  c.normal_stiffness = 0;
  c.impact_speed = 0;
  EXPECT_THROW(DemSystem(c, SphereSet{}, {}), std::invalid_argument);
  c.impact_speed = 1;
  c.normal_stiffness = 1e6;
  c.restitution = 0;
  EXPECT_THROW(DemSystem(c, SphereSet{}, {}), std::invalid_argument);
  SphereSet s;
  EXPECT_THROW(s.add({0, 0, 0}, -1, 1000), std::invalid_argument);
  EXPECT_THROW(s.add({0, 0, 0}, 0.1, std::nan("")), std::invalid_argument);
}

}  // namespace

TEST(DemSystem, PeriodicImagesCollideAndThreadsGiveTheSameBits) {
  // Two spheres approach each other across the periodic face x = 0 = L: they must bounce.
  DemConfig c;
  c.gravity = {0, 0, 0};
  c.normal_stiffness = 1e6;
  c.restitution = 0.9;
  c.periodic = {true, true, false};
  c.box_lower = {0, 0, 0};
  c.box_upper = {1, 1, 1};
  SphereSet s;
  s.add({0.06, 0.5, 0.5}, kRadius, kDensity);
  s.add({0.94, 0.5, 0.5}, kRadius, kDensity);
  s.velocity[0] = {-0.5, 0, 0};
  s.velocity[1] = {0.5, 0, 0};
  DemSystem d(c, std::move(s), {});
  while (d.time() < 0.2) d.advance(d.stable_time_step());
  EXPECT_GT(d.spheres().velocity[0][0], 0.4);  // bounced back, e = 0.9 (capped: ~0.9)
  EXPECT_LT(d.spheres().velocity[1][0], -0.4);

  // A periodic stack of 9000 spheres on a floor, each pressed on the one below by 0.5% of its
  // radius at the start and jittered sideways by up to 1.5%, some of the lowest fixed, on 1, 2
  // and 3 threads: bitwise equal, with rolling resistance (contact_force) and without (the
  // contact blocks, whose 3 chunks of spheres (DemSystem::chunk_size) the threads share out
  // differently).
  const auto run = [](int threads, double rolling) {
    omp_set_num_threads(threads);
    DemConfig p;
    p.normal_stiffness = 1e6;
    p.rolling_ratio = rolling;
    p.periodic = {true, true, false};
    p.box_lower = {0, 0, 0};
    p.box_upper = {1.2, 1.2, 2.0};
    SphereSet layer;
    for (int k = 0; k < 10; ++k) {
      for (int j = 0; j < 30; ++j) {
        for (int i = 0; i < 30; ++i) {
          layer.add({0.02 + 0.04 * i + 3e-4 * std::sin(i + 3.0 * j + 7.0 * k), 0.02 + 0.04 * j,
                     0.02 + 0.0399 * k},
                    0.02, kDensity, k == 0 && (i + j) % 7 == 0);
        }
      }
    }
    DemSystem sys(p, std::move(layer), {{{0, 0, 0}, {0, 0, 1}}});
    long contacts = 0;
    for (int step = 0; step < 100; ++step) {
      sys.advance(sys.stable_time_step());
      contacts += sys.contact_count();
    }
    EXPECT_GT(contacts / 100, 10000);  // on average over the steps: most pairs touch
    // Every pair's loads reach both spheres (those across chunks too), fixed ones included:
    // the contacts cancel, and the spheres' loads add up to their weight less what they press
    // on the floor.
    const SphereSet& s = sys.spheres();
    Vec3 total{}, weight{};
    for (std::size_t i = 0; i < s.size(); ++i) {
      total += s.force[i];
      weight += s.mass[i] * p.gravity;
    }
    const Vec3 on_floor = sys.wall_forces().at(0);
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(total[a], weight[a] - on_floor[a], 1e-9 * -weight[2]);
    return sys.spheres().position;
  };
  const int threads = omp_get_max_threads();
  for (const double rolling : {0.12, 0.0}) {
    const auto one = run(1, rolling), two = run(2, rolling), three = run(3, rolling);
    omp_set_num_threads(threads);
    ASSERT_EQ(one.size(), two.size());
    ASSERT_EQ(one.size(), three.size());
    for (std::size_t i = 0; i < one.size(); ++i) {
      ASSERT_EQ(one[i], two[i]) << rolling << " " << i;
      ASSERT_EQ(one[i], three[i]) << rolling << " " << i;
    }
  }
}

namespace {

// A sphere dropped from 1 mm above a wall settles under gravity; returns its final height.
double settle_on(const Walls& walls, const Vec3& start) {
  SphereSet s;
  s.add(start, kRadius, kDensity);
  DemConfig c;
  c.normal_stiffness = 1e5;
  c.restitution = 0.2;
  c.friction = 0.4;
  DemSystem d(c, std::move(s), walls);
  for (int k = 0; k < 20000; ++k) d.advance(d.stable_time_step());
  EXPECT_LT(std::abs(d.spheres().velocity[0][2]), 1e-6);
  return d.spheres().position[0][2];
}

// A flat square of 2 x 2 cells, 8 triangles, with halo R_h, its surface at z = 0.
Walls flat_mesh(double halo) {
  Walls w;
  const double step = 0.2, z = -halo;
  for (int j = 0; j < 2; ++j) {
    for (int i = 0; i < 2; ++i) {
      const Vec3 p00{i * step, j * step, z}, p10{(i + 1) * step, j * step, z},
          p01{i * step, (j + 1) * step, z}, p11{(i + 1) * step, (j + 1) * step, z};
      w.triangles.push_back({p00, p10, p11, halo, 7});
      w.triangles.push_back({p00, p11, p01, halo, 7});
    }
  }
  return w;
}

}  // namespace

// On a triangulated flat surface a sphere rests where it rests on the plane, R - m g / K_n
// above it, whether it lands inside a face, on an edge shared by two triangles, or on a vertex
// shared by six: one contact per surface (section 9.1's sphero-polyhedral walls).
TEST(DemSystem, TriangleMeshCarriesASphereOnceAtFacesEdgesAndVertices) {
  const double plane =
      settle_on(std::vector<PlaneWall>{{{0, 0, 0}, {0, 0, 1}}}, {0.15, 0.05, 0.051});
  const double m = kDensity * 4.0 / 3.0 * M_PI * std::pow(kRadius, 3);
  EXPECT_NEAR(plane, kRadius - m * 9.81 / 1e5, 1e-9);
  for (const Vec3 at : {Vec3{0.13, 0.05, 0.051},         // inside a face
                        Vec3{0.1, 0.1, 0.051},           // on the diagonal edge
                        Vec3{0.2, 0.13, 0.051},          // on an edge between cells
                        Vec3{0.2, 0.2, 0.051},           // on the centre vertex
                        Vec3{0.202, 0.199, 0.051},       // beside it, the others' edges in reach
                        Vec3{0.1012, 0.0995, 0.051}}) {  // beside the diagonal edge
    EXPECT_NEAR(settle_on(flat_mesh(0.01), at), plane, 1e-9) << at[0] << ", " << at[1];
  }
  // A capsule (segment with a halo) under the sphere carries it R + R_h - m g / K_n above its
  // axis.
  Walls rod;
  rod.segments.push_back({{-1, 0.05, 0}, {1, 0.05, 0}, 0.01});
  EXPECT_NEAR(settle_on(rod, {0.15, 0.05, 0.061}), 0.01 + plane, 1e-9);
}

// A crest beside the face a sphere rests on stops it (section 9.1: contacts by feature): a
// floor, a step of R/2 (a vertical face) and the upper floor, one surface of triangles. A
// sphere rolling at 0.2 m/s (no rolling resistance), far too slow to climb, meets the step's edge,
// which stands out of the floor's plane: it neither passes the step's face nor rises.
TEST(DemSystem, ACrestBesideTheFaceASphereRestsOnStopsIt) {
  const double step = 0.3, height = 0.5 * kRadius, halo = 0.002, v0 = 0.2;
  Walls w;
  const auto square = [&](const Vec3& p, const Vec3& u, const Vec3& v) {
    w.triangles.push_back({p, p + u, p + u + v, halo, 4});
    w.triangles.push_back({p, p + u + v, p + v, halo, 4});
  };
  square({-0.5, -0.5, -halo}, {step + 0.5, 0, 0}, {0, 1, 0});   // the floor
  square({step, -0.5, -halo}, {0, 0, height}, {0, 1, 0});       // the step's face
  square({step, -0.5, height - halo}, {0.5, 0, 0}, {0, 1, 0});  // the upper floor
  SphereSet s;
  s.add({0.2, 0, kRadius}, kRadius, kDensity);
  s.velocity[0] = {v0, 0, 0};
  s.angular_velocity[0] = {0, v0 / kRadius, 0};  // rolling
  DemConfig c;
  c.normal_stiffness = 1e5;
  c.restitution = 0.5;
  c.rolling_ratio = 0;  // so that it rolls on to the step
  DemSystem d(c, std::move(s), w);
  double furthest = 0, highest = 0;
  while (d.time() < 1.0) {
    d.advance(d.stable_time_step());
    furthest = std::max(furthest, d.spheres().position[0][0]);
    highest = std::max(highest, d.spheres().position[0][2]);
  }
  std::printf(
      "DEM sphere at a step of R/2: furthest x = %.4f m (the edge at %.4f), highest z = "
      "%.4f m, final v_x = %.3f m/s\n",
      furthest, step, highest, d.spheres().velocity[0][0]);
  // Touching the edge (at z = H - R_h) the centre is sqrt((R + R_h)^2 - (R - H + R_h)^2) short
  // of it.
  const double short_of_edge =
      std::sqrt(std::pow(kRadius + halo, 2) - std::pow(kRadius - height + halo, 2));
  EXPECT_LT(furthest, step - 0.9 * short_of_edge);
  EXPECT_LT(highest, kRadius + 0.2 * height);
}

// Down an incline, on a triangulated one the sphere follows the plane's trajectory: down 35
// degrees (tan 35 deg = 0.70 exceeds mu = 0.4 and the rolling resistance eta_r mu: it slides
// and rolls) and down 10 degrees without rolling resistance (it rolls without slipping, held by
// its tangential spring).
// Its springs pass from one triangle's face to the next (section 9.1), so the two agree to
// 1e-9 of the distance travelled (restarted at each face, the rolling one was 4.5e-5 off).
TEST(DemSystem, SphereRollsDownATriangulatedInclineAsDownAPlane) {
  for (const double degrees : {35.0, 10.0}) {
    const double slope = degrees * M_PI / 180;
    const Vec3 normal{-std::sin(slope), 0, std::cos(slope)},
        along{std::cos(slope), 0, std::sin(slope)};
    const auto run = [&](const Walls& walls) {
      SphereSet s;
      s.add(kRadius * normal, kRadius, kDensity);
      DemConfig c;
      c.normal_stiffness = 1e5;
      c.restitution = 0.2;
      c.friction = 0.4;
      c.rolling_ratio = degrees < 30 ? 0.0 : 0.12;  // eta_r mu = 0.4 would hold it at 10 degrees
      DemSystem d(c, std::move(s), walls);
      while (d.time() < 0.4) d.advance(d.stable_time_step());
      return d.spheres().position[0];
    };
    const Vec3 on_plane = run(std::vector<PlaneWall>{{{0, 0, 0}, normal}});
    Walls mesh;
    for (int i = -10; i < 10; ++i) {
      const Vec3 p0 = (0.1 * i) * along + Vec3{0, -0.5, 0},
                 p1 = (0.1 * (i + 1)) * along + Vec3{0, -0.5, 0};
      const Vec3 q0 = p0 + Vec3{0, 1, 0}, q1 = p1 + Vec3{0, 1, 0};
      mesh.triangles.push_back({p0, p1, q1, 0, 0});
      mesh.triangles.push_back({p0, q1, q0, 0, 0});
    }
    const Vec3 on_mesh = run(mesh);
    const double travelled = norm(on_plane - kRadius * normal);
    std::printf(
        "DEM sphere down a triangulated %.0f degree incline: %.4f m, %.3g m from the "
        "plane's\n",
        degrees, travelled, norm(on_mesh - on_plane));
    EXPECT_GT(travelled, 0.05);  // it went down the slope (x decreasing: the incline falls to -x)
    EXPECT_LT(norm(on_mesh - on_plane), 1e-9 * travelled) << degrees << " degrees";
  }
}

// A wall's own mu (section 9.2: "or the wall's mu"). A sphere launched sliding without spin
// slows at mu g until it rolls, at t = 2 v_0 / (7 mu g). In a system of mu = 0.4, on a plane
// and on a triangulated floor of mu = 0.1, it still slides at t = 0.1 s (rolling at 0.29 s):
// v = v_0 - 0.1 g t, with and without rolling resistance (which acts on the spin only while
// the sphere slides). On a plane without a mu of its own it rolls from 0.073 s at (5/7) v_0.
TEST(DemSystem, AWallWithItsOwnFrictionSlowsASlidingSphereByIt) {
  const double g = 9.81, v0 = 1.0, duration = 0.1, k_n = 1e5;
  const double m = kDensity * 4.0 / 3.0 * M_PI * std::pow(kRadius, 3);
  const auto slide = [&](const Walls& walls, double rolling_ratio) {
    SphereSet s;
    s.add({0.1, 0.2, kRadius - m * g / k_n}, kRadius, kDensity);  // resting overlap
    s.velocity[0] = {v0, 0, 0};
    DemConfig c;
    c.normal_stiffness = k_n;
    c.restitution = 0.2;
    c.friction = 0.4;
    c.rolling_ratio = rolling_ratio;
    c.gravity = {0, 0, -g};
    DemSystem d(c, std::move(s), walls);
    while (d.time() < duration) d.advance(d.stable_time_step());
    return d.spheres().velocity[0][0];  // at t = 0.1 s to a step (3.7e-4 s)
  };
  Walls plane(std::vector<PlaneWall>{{{0, 0, 0}, {0, 0, 1}, 0.1}});
  Walls mesh = flat_mesh(0.01);
  for (TriangleWall& t : mesh.triangles) t.friction = 0.1;
  const double sliding = v0 - 0.1 * g * duration;
  for (const double rolling : {0.0, 0.12}) {
    EXPECT_NEAR(slide(plane, rolling), sliding, 2e-3 * v0) << "plane, rolling " << rolling;
    EXPECT_NEAR(slide(mesh, rolling), sliding, 2e-3 * v0) << "mesh, rolling " << rolling;
  }
  const double on_system_mu = slide(std::vector<PlaneWall>{{{0, 0, 0}, {0, 0, 1}}}, 0.0);
  EXPECT_NEAR(on_system_mu, 5.0 / 7.0 * v0, 1e-2 * v0);
  // A wall's mu out of range is refused, naming the wall.
  for (const double bad : {-0.1, std::numeric_limits<double>::quiet_NaN()}) {
    Walls w = mesh;
    w.triangles[3].friction = bad;
    try {
      DemSystem d(DemConfig{}, SphereSet{}, w);
      ADD_FAILURE() << "accepted friction " << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("triangle wall 3: friction"), std::string::npos)
          << e.what();
    }
  }
}

// The terrain as DEM triangles: on a 30 degree inclined plane, every bed point lies exactly
// one halo from the mesh (the halo's outer surface is the terrain); 2 triangles per cell.
TEST(DemTerrainMesh, HaloSurfaceIsTheTerrain) {
  const auto bed = debris::terrain::inclined_plane(30 * M_PI / 180);
  const double halo = 0.01;
  const auto t = terrain_triangles(*bed, 0, 1, -0.5, 0.5, 0.1, halo, 3);
  ASSERT_EQ(t.size(), 2u * 10 * 10);
  for (const auto& tri : t) EXPECT_EQ(tri.surface, 3u);
  for (double x : {0.05, 0.33, 0.71}) {
    for (double y : {-0.4, 0.02, 0.27}) {
      const auto p = bed->position(x, y);
      double nearest = 1e9;
      for (const auto& tri : t) {
        bool on_face = false;
        nearest = std::min(nearest, norm(Vec3{p[0], p[1], p[2]} -
                                         closest_point_on_triangle({p[0], p[1], p[2]}, tri.a, tri.b,
                                                                   tri.c, on_face)));
      }
      EXPECT_NEAR(nearest, halo, 1e-12) << x << ", " << y;
    }
  }
  EXPECT_THROW(terrain_triangles(*bed, 0, 1, 0, 1, 1e-4, halo, 0), std::invalid_argument);
}

// contact_forces is each sphere's contact force alone, before and after new external loads (the
// SPH loads of the next step), for free and fixed spheres alike: a free sphere resting on a
// fixed one presses on it with m g, whatever loads the fixed one is given.
TEST(DemSystem, ContactForcesLeaveOutTheExternalLoadsOfFixedSpheresToo) {
  SphereSet s;
  s.add({0, 0, 0}, kRadius, kDensity, true);
  const std::size_t top = s.add({0, 0, 2 * kRadius}, kRadius, kDensity);
  DemConfig c;
  c.normal_stiffness = 1e5;
  c.restitution = 0.2;
  DemSystem d(c, std::move(s), Walls{});
  const double weight = d.spheres().mass[top] * 9.81;
  while (d.time() < 1.0) d.advance(d.stable_time_step());  // settled on the fixed sphere
  const auto before = d.contact_forces();
  EXPECT_NEAR(before[0][2], -weight, 1e-6 * weight);
  EXPECT_NEAR(before[top][2], weight, 1e-6 * weight);
  d.set_external_loads({{5, -3, 7}, {0, 0, 0}}, {{1, 2, 3}, {0, 0, 0}});
  const auto after = d.contact_forces();
  for (std::size_t i = 0; i < after.size(); ++i)
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(after[i][a], before[i][a], 1e-9) << i << " " << a;
}

// A sphere held in the middle of a run (a boulder that left the domain) meets its contacts as
// a fixed body at once: on the vectorised block path (linear, no rolling resistance) its pairs'
// dampings follow the new m_e, as a system loaded from a checkpoint of the same state has them.
TEST(DemSystem, AHeldSphereIsFixedForItsContactsAtOnce) {
  DemSystem first = box_of_spheres(3, NormalModel::linear, 0.0);
  const double dt = first.stable_time_step();
  while (first.time() < 1.5) first.advance(dt);  // near rest: the pair list holds for a while
  ASSERT_GT(first.contact_count(), 3);
  const long builds = first.pair_list_builds();
  // The sphere with the largest contact force.
  const std::vector<Vec3> contact = first.contact_forces();
  std::size_t held = 0;
  for (std::size_t i = 1; i < contact.size(); ++i)
    if (norm(contact[i]) > norm(contact[held])) held = i;
  ASSERT_GT(norm(contact[held]), 0.0);
  first.hold(held);
  debris::io::CheckpointWriter out;
  first.save_state(out);
  const auto path = std::filesystem::temp_directory_path() / "debris_dem_hold.ckpt";
  out.write(path);
  DemSystem second = box_of_spheres(3, NormalModel::linear, 0.0);
  second.load_state(debris::io::CheckpointReader(path));
  std::filesystem::remove(path);
  for (int k = 0; k < 500; ++k) {
    first.advance(dt);
    second.advance(dt);
  }
  EXPECT_TRUE(first.spheres().fixed[held]);
  EXPECT_EQ(first.pair_list_builds(), builds);  // no rebuild refreshed the pairs meanwhile
  for (std::size_t i = 0; i < first.spheres().size(); ++i) {
    EXPECT_EQ(first.spheres().position[i], second.spheres().position[i]) << "sphere " << i;
    EXPECT_EQ(first.spheres().velocity[i], second.spheres().velocity[i]) << "sphere " << i;
  }
}

TEST(DemSystem, ACheckpointContinuesBitForBit) {
  // A pile half-way to rest (contacts sliding, tangential and rolling springs loaded): saved,
  // loaded into a system built the same way, both go on and agree to the bit, contact history
  // included; without the history they would not.
  DemSystem first = box_of_spheres(3, NormalModel::linear);
  const double dt = first.stable_time_step();
  while (first.time() < 0.4) first.advance(dt);
  ASSERT_GT(first.contact_count(), 10);
  debris::io::CheckpointWriter out;
  first.save_state(out);
  const auto path = std::filesystem::temp_directory_path() / "debris_dem_checkpoint.ckpt";
  out.write(path);
  DemSystem second = box_of_spheres(3, NormalModel::linear);
  second.load_state(debris::io::CheckpointReader(path));
  for (int k = 0; k < 2000; ++k) {
    first.advance(dt);
    second.advance(dt);
  }
  const auto bits = [](const std::vector<Vec3>& v) {
    std::vector<double> values;
    for (const auto& x : v) values.insert(values.end(), {x[0], x[1], x[2]});
    return values;
  };
  EXPECT_EQ(bits(first.spheres().position), bits(second.spheres().position));
  EXPECT_EQ(bits(first.spheres().angular_velocity), bits(second.spheres().angular_velocity));
  EXPECT_EQ(first.elastic_energy(), second.elastic_energy());
  EXPECT_EQ(first.pair_list_builds(), second.pair_list_builds());
  // Another pile does not load it.
  DemSystem small = box_of_spheres(2, NormalModel::linear);
  EXPECT_THROW(small.load_state(debris::io::CheckpointReader(path)), std::runtime_error);
  std::filesystem::remove(path);
}

// The orientation update against the exact rotation about a fixed axis, in both branches of
// `rotate` (the small-angle series, every DEM step, and sin/cos): after k steps the quaternion
// is (cos(k a), sin(k a) n) with a = |w| dt / 2, to round-off, and stays unit length.
TEST(DemBodies, OrientationFollowsTheExactRotation) {
  const Vec3 axis = (1.0 / std::sqrt(14.0)) * Vec3{1, -2, 3};
  for (double half : {1e-7, 1e-4, 9e-3, 1.1e-2, 0.3}) {
    SCOPED_TRACE(half);
    const double speed = 7.0, dt = 2 * half / speed;
    Quaternion q{1, 0, 0, 0};
    const int steps = 1000;
    for (int k = 0; k < steps; ++k) q = rotate(q, speed * axis, dt);
    const double angle = steps * half;
    EXPECT_NEAR(q[0], std::cos(angle), 2e-13);
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(q[a + 1], std::sin(angle) * axis[a], 2e-13);
    EXPECT_NEAR(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3], 1.0, 1e-14);
  }
  const Quaternion q{0.5, 0.5, 0.5, 0.5};
  EXPECT_EQ(rotate(q, Vec3{}, 1e-3), q);  // no spin: unchanged
}

// The turn is by the world-frame angular velocity (section 9.4: q (x) r_b with the body-frame
// axis w_b = Q^T w): a sphere tilted by 90 degrees about x and spun about the world z axis
// carries each body vector about world z, x_world(t) = R_z(|w| t) x_world(0). Both paths:
// `rotate` (both branches) and the DEM step's vectorised turn (first_half_step).
TEST(DemBodies, OrientationTurnsAboutTheWorldAxisOfTheSpin) {
  const double s = std::sqrt(0.5);
  const Quaternion tilted{s, s, 0, 0};  // 90 degrees about x: body z lies along world -y
  const Vec3 spin{0, 0, 2.0};
  const double angle = 0.5 * M_PI;  // the total turn, |w| t
  const auto expect_turned = [&](const Quaternion& q) {
    for (const Vec3& b : {Vec3{1, 0, 0}, Vec3{0, 1, 0}, Vec3{0, 0, 1}, Vec3{0.3, -0.4, 0.5}}) {
      const Vec3 x0 = to_world(tilted, b), x = to_world(q, b);
      const Vec3 expected{std::cos(angle) * x0[0] - std::sin(angle) * x0[1],
                          std::sin(angle) * x0[0] + std::cos(angle) * x0[1], x0[2]};
      for (int a = 0; a < 3; ++a) EXPECT_NEAR(x[a], expected[a], 2e-11) << a;
    }
  };
  for (int steps : {1, 40, 20000}) {  // sin/cos, sin/cos, series (a = 3.9e-5)
    SCOPED_TRACE(steps);
    const double dt = angle / norm(spin) / steps;
    Quaternion q = tilted;
    for (int k = 0; k < steps; ++k) q = rotate(q, spin, dt);
    expect_turned(q);
  }
  SphereSet set;
  set.add({0, 0, 0}, 0.1, 2650);
  set.orientation[0] = tilted;
  set.angular_velocity[0] = spin;
  set.reset_loads({0, 0, 0});
  const int steps = 20000;
  for (int k = 0; k < steps; ++k) first_half_step(set, angle / norm(spin) / steps);
  expect_turned(set.orientation[0]);
}
