// result.h5 and result.xdmf for particles: a polyvertex point cloud whose positions and
// particle count change from snapshot to snapshot, with scalar and 3-component vector fields.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "debris/io/result_file.hpp"
#include "debris/runtime/run_loop.hpp"

namespace io = debris::io;
namespace runtime = debris::runtime;

namespace {

// A fresh directory per test, removed at the end.
class TempDir {
 public:
  explicit TempDir(const std::string& name)
      : path_(std::filesystem::temp_directory_path() /
              ("debris_" + name + "_" + std::to_string(getpid()))) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// n particles on a line, moved by `shift`.
io::Mesh particle_mesh(long n, double shift) {
  io::Mesh mesh;
  mesh.topology = io::Topology::polyvertex;
  mesh.centring = io::Centring::node;
  mesh.field_shape = {n};
  for (long i = 0; i < n; ++i) {
    mesh.nodes.push_back(static_cast<double>(i) + shift);
    mesh.nodes.push_back(0.5 * static_cast<double>(i));
    mesh.nodes.push_back(-shift);
  }
  return mesh;
}

// Scalar "pressure" (one value per particle) and vector "velocity" (three per particle),
// distinct for every snapshot s.
std::vector<io::Field> particle_fields(long n, int s) {
  io::Field pressure{"pressure", "Pa", {}};
  io::Field velocity{"velocity", "m/s", {}, 3};
  for (long i = 0; i < n; ++i) {
    pressure.values.push_back(1000.0 * s + static_cast<double>(i));
    for (int c = 0; c < 3; ++c) velocity.values.push_back(100.0 * s + 10.0 * i + c);
  }
  return {pressure, velocity};
}

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Well-formed enough for XDMF: every element closes, in order, and there is one root.
// (No comments, CDATA or '>' inside attribute values in what ResultFile writes.) Returns
// the first problem, empty when there is none.
std::string tag_problem(const std::string& xml) {
  std::vector<std::string> open;
  int roots = 0;
  for (size_t at = xml.find('<'); at != std::string::npos; at = xml.find('<', at + 1)) {
    const size_t end = xml.find('>', at);
    if (end == std::string::npos) return "unterminated tag";
    const std::string tag = xml.substr(at + 1, end - at - 1);
    if (tag.starts_with('?')) continue;
    if (tag.starts_with('/')) {
      const std::string name = tag.substr(1);
      if (open.empty() || open.back() != name) return "stray </" + name + ">";
      open.pop_back();
      continue;
    }
    if (open.empty()) ++roots;
    if (!tag.ends_with('/')) open.push_back(tag.substr(0, tag.find_first_of(" \t\n")));
  }
  if (!open.empty()) return "<" + open.back() + "> never closes";
  if (roots != 1) return std::to_string(roots) + " root elements";
  return "";
}

// How often `needle` occurs in `text`.
int count(const std::string& text, const std::string& needle) {
  int n = 0;
  for (size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1)) ++n;
  return n;
}

// The particle counts of the XDMF's Polyvertex topologies, in order.
std::vector<long> polyvertex_counts(const std::string& xdmf) {
  const std::string key = "TopologyType=\"Polyvertex\" NumberOfElements=\"";
  std::vector<long> counts;
  for (size_t at = xdmf.find(key); at != std::string::npos; at = xdmf.find(key, at + 1))
    counts.push_back(std::stol(xdmf.substr(at + key.size())));
  return counts;
}

const std::vector<long> particle_counts{5, 4, 2};

// Writes the 3 snapshots of 5, 4 and 2 particles into `path`.
void write_series(const std::filesystem::path& path) {
  io::ResultFile result(path, {"particles", "sph test", "{}"});
  result.write_mesh(particle_mesh(particle_counts[0], 0.0));
  for (int s = 0; s < 3; ++s)
    result.write_snapshot(particle_mesh(particle_counts[s], 0.1 * s), 0.5 * s, 10L * s,
                          particle_fields(particle_counts[s], s), {{"mass", 2.0 - s}});
  EXPECT_EQ(result.snapshot_count(), 3);
}

}  // namespace

TEST(ResultFileParticles, EverySnapshotReadsBackWithItsOwnParticleCount) {
  TempDir dir("particles_read");
  const auto path = dir.path() / "result.h5";
  write_series(path);

  const auto snapshots = io::list_snapshots(path);
  ASSERT_EQ(snapshots.size(), 3u);
  for (int s = 0; s < 3; ++s) {
    const long n = particle_counts[s];
    SCOPED_TRACE("snapshot " + std::to_string(s));
    EXPECT_EQ(snapshots[s].index, s);
    EXPECT_DOUBLE_EQ(snapshots[s].time, 0.5 * s);
    EXPECT_EQ(snapshots[s].step, 10L * s);
    // The positions are geometry, not a field.
    EXPECT_EQ(snapshots[s].fields, (std::vector<std::string>{"pressure", "velocity"}));

    const auto expected = particle_fields(n, s);
    std::vector<long> shape;
    const auto pressure = io::read_field(path, s, "pressure", shape);
    EXPECT_EQ(shape, (std::vector<long>{n}));
    EXPECT_EQ(pressure.components, 1);
    EXPECT_EQ(pressure.values, expected[0].values);

    const auto velocity = io::read_field(path, s, "velocity", shape);
    EXPECT_EQ(shape, (std::vector<long>{n, 3}));
    EXPECT_EQ(velocity.components, 3);
    EXPECT_EQ(velocity.values, expected[1].values);

    const auto points = io::read_field(path, s, "points", shape);
    EXPECT_EQ(shape, (std::vector<long>{n, 3}));
    EXPECT_EQ(points.components, 3);
    EXPECT_EQ(points.values, particle_mesh(n, 0.1 * s).nodes);
  }
}

TEST(ResultFileParticles, XdmfHasOnePolyvertexGridPerSnapshotWithVectorAttributes) {
  TempDir dir("particles_xdmf");
  write_series(dir.path() / "result.h5");
  const auto xdmf = read_text(dir.path() / "result.xdmf");

  EXPECT_EQ(tag_problem(xdmf), "") << xdmf;
  EXPECT_EQ(count(xdmf, "<Grid "), 4) << xdmf;  // the temporal collection and 3 snapshots
  EXPECT_EQ(count(xdmf, "</Grid>"), 4);
  EXPECT_EQ(polyvertex_counts(xdmf), particle_counts) << xdmf;
  EXPECT_EQ(count(xdmf, "NodesPerElement=\"1\""), 3);
  EXPECT_EQ(count(xdmf, "Quadrilateral"), 0);
  EXPECT_EQ(count(xdmf, "/mesh/"), 0);  // no fixed geometry
  EXPECT_EQ(count(xdmf, "Center=\"Node\""), 6);
  EXPECT_EQ(count(xdmf, "AttributeType=\"Scalar\""), 3);
  EXPECT_EQ(count(xdmf, "AttributeType=\"Vector\""), 3);
  for (int s = 0; s < 3; ++s) {
    const std::string n = std::to_string(particle_counts[s]);
    const std::string group = "result.h5:/snapshots/" + std::to_string(s) + "/";
    EXPECT_EQ(count(xdmf, "<DataItem Dimensions=\"" + n +
                              " 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" + group +
                              "points</DataItem>"),
              1)
        << xdmf;
    EXPECT_EQ(count(xdmf, "Dimensions=\"" + n + " 3\" NumberType=\"Float\" Precision=\"8\" " +
                              "Format=\"HDF\">" + group + "velocity<"),
              1);
    EXPECT_EQ(count(xdmf, "Dimensions=\"" + n + "\" NumberType=\"Float\" Precision=\"8\" " +
                              "Format=\"HDF\">" + group + "pressure<"),
              1);
  }
}

TEST(ResultFileParticles, FieldOfTheWrongSizeThrowsNamingTheFieldAndWritesNothing) {
  TempDir dir("particles_mismatch");
  const auto path = dir.path() / "result.h5";
  io::ResultFile result(path, {"particles", "sph test", "{}"});
  result.write_mesh(particle_mesh(5, 0.0));
  result.write_snapshot(particle_mesh(5, 0.0), 0.0, 0, particle_fields(5, 0), {});

  // 4 particles now, but the fields still have 5.
  try {
    result.write_snapshot(particle_mesh(4, 0.1), 0.5, 1, particle_fields(5, 1), {});
    FAIL() << "no exception";
  } catch (const std::logic_error& e) {
    EXPECT_NE(std::string(e.what()).find("pressure"), std::string::npos) << e.what();
  }
  // A vector field with one value per particle instead of three.
  auto fields = particle_fields(4, 1);
  fields[1].values.resize(4);
  try {
    result.write_snapshot(particle_mesh(4, 0.1), 0.5, 1, fields, {});
    FAIL() << "no exception";
  } catch (const std::logic_error& e) {
    EXPECT_NE(std::string(e.what()).find("velocity"), std::string::npos) << e.what();
  }
  EXPECT_EQ(result.snapshot_count(), 1);
  EXPECT_EQ(io::list_snapshots(path).size(), 1u);

  // The failed attempts left no half snapshot: the next one is snapshot 1.
  result.write_snapshot(particle_mesh(4, 0.1), 0.5, 1, particle_fields(4, 1), {});
  const auto snapshots = io::list_snapshots(path);
  ASSERT_EQ(snapshots.size(), 2u);
  std::vector<long> shape;
  io::read_field(path, 1, "velocity", shape);
  EXPECT_EQ(shape, (std::vector<long>{4, 3}));
}

// Two boulders with each snapshot: their centres and fields under boulders/, read back with
// their shapes, and a sidecar result.boulders.xdmf with one Polyvertex of 2 per snapshot. A
// body field of the wrong size throws and writes nothing.
TEST(ResultFileParticles, BouldersGoWithEachSnapshotAndTheirOwnXdmf) {
  TempDir dir("particles_boulders");
  const auto path = dir.path() / "result.h5";
  io::BodySet bodies;
  bodies.centres = {0, 0, 1, 2, 0, 1};
  bodies.fields.push_back({"radius", "m", {0.5, 0.25}});
  bodies.fields.push_back({"velocity", "m/s", {1, 0, 0, 0, 0, -1}, 3});
  bodies.fields.push_back({"orientation", "1", {1, 0, 0, 0, 0, 1, 0, 0}, 4});
  {
    io::ResultFile result(path, {"particles", "sph test", "{}"});
    result.write_mesh(particle_mesh(5, 0.0));
    result.write_snapshot(particle_mesh(5, 0.0), 0.0, 0, particle_fields(5, 0), {}, &bodies);
    io::BodySet wrong = bodies;
    wrong.fields[1].values.pop_back();
    EXPECT_THROW(
        result.write_snapshot(particle_mesh(5, 0.1), 0.5, 1, particle_fields(5, 1), {}, &wrong),
        std::logic_error);
    EXPECT_EQ(result.snapshot_count(), 1);
    result.write_snapshot(particle_mesh(5, 0.1), 0.5, 1, particle_fields(5, 1), {}, &bodies);
  }
  const auto snapshots = io::list_snapshots(path);
  ASSERT_EQ(snapshots.size(), 2u);
  for (int s = 0; s < 2; ++s) {
    std::vector<long> shape;
    EXPECT_EQ(io::read_field(path, s, "boulders/points", shape).values, bodies.centres);
    EXPECT_EQ(shape, (std::vector<long>{2, 3}));
    EXPECT_EQ(io::read_field(path, s, "boulders/radius", shape).values, bodies.fields[0].values);
    EXPECT_EQ(shape, (std::vector<long>{2}));
    io::read_field(path, s, "boulders/orientation", shape);
    EXPECT_EQ(shape, (std::vector<long>{2, 4}));
    // The particle fields are listed without the boulders.
    for (const auto& f : snapshots[s].fields) EXPECT_NE(f, "boulders");
  }
  const std::string xdmf = read_text(dir.path() / "result.boulders.xdmf");
  EXPECT_EQ(tag_problem(xdmf), "");
  EXPECT_EQ(polyvertex_counts(xdmf), (std::vector<long>{2, 2}));
  EXPECT_EQ(count(xdmf, "Name=\"radius\""), 2);
  EXPECT_EQ(count(xdmf, "AttributeType=\"Matrix\""), 2);  // the quaternions
}

// Gauges: one dataset per name under /gauges beside time and step, read back as CSV in the
// order recorded with the units in the header; a row with other names throws.
TEST(ResultFileParticles, GaugesReadBackAsCsvInTheirOrder) {
  TempDir dir("particles_gauges");
  const auto path = dir.path() / "result.h5";
  {
    io::ResultFile result(path, {"particles", "sph test", "{}"});
    EXPECT_EQ(io::gauges_csv(path), "time (s),step\n");
    result.append_gauges(0.0, 0, {{"zeta", "N", 1.5}, {"alpha", "m", -2}});
    result.append_gauges(0.25, 7, {{"zeta", "N", 2.5}, {"alpha", "m", 0.125}});
    EXPECT_THROW(result.append_gauges(0.5, 9, {{"alpha", "m", 1}}), std::logic_error);
    EXPECT_THROW(result.append_gauges(0.5, 9, {{"alpha", "m", 1}, {"zeta", "N", 1}}),
                 std::logic_error);
  }
  EXPECT_EQ(io::gauges_csv(path),
            "time (s),step,zeta (N),alpha (m)\n"
            "0,0,1.5,-2\n"
            "0.25,7,2.5,0.125\n");
}

TEST(ResultFileParticles, PolyvertexSnapshotNeedsItsMeshAndANodeCountShape) {
  TempDir dir("particles_misuse");
  io::ResultFile result(dir.path() / "result.h5", {"particles", "sph test", "{}"});
  auto cell_centred = particle_mesh(3, 0.0);
  cell_centred.centring = io::Centring::cell;
  EXPECT_THROW(result.write_mesh(cell_centred), std::logic_error);
  result.write_mesh(particle_mesh(3, 0.0));
  EXPECT_THROW(result.write_snapshot(0.0, 0, particle_fields(3, 0), {}), std::logic_error);
  auto wrong_shape = particle_mesh(3, 0.0);
  wrong_shape.field_shape = {1, 3};
  EXPECT_THROW(result.write_snapshot(wrong_shape, 0.0, 0, particle_fields(3, 0), {}),
               std::logic_error);
  io::Mesh quadrilateral;
  EXPECT_THROW(result.write_snapshot(quadrilateral, 0.0, 0, {}, {}), std::logic_error);
  auto named_points = particle_fields(3, 0);
  named_points[0].name = "points";
  EXPECT_THROW(result.write_snapshot(particle_mesh(3, 0.0), 0.0, 0, named_points, {}),
               std::logic_error);
  EXPECT_EQ(result.snapshot_count(), 0);
}

TEST(ResultFileParticles, StandaloneSnapshotFileKeepsEachFieldsShape) {
  TempDir dir("particles_standalone");
  const auto path = dir.path() / "result.h5";
  write_series(path);
  // What `debris fetch --snapshot` does with the fields ReadSnapshot streams.
  std::vector<io::Field> fields;
  std::vector<std::vector<long>> shapes;
  for (const std::string name : {"pressure", "velocity", "points"}) {
    std::vector<long> shape;
    fields.push_back(io::read_field(path, 2, name, shape));
    shapes.push_back(shape);
  }
  const auto out = dir.path() / "snapshot.h5";
  io::write_snapshot_file(out, 2, 1.0, fields, shapes);
  EXPECT_TRUE(std::filesystem::exists(out));
  EXPECT_THROW(io::write_snapshot_file(out, 2, 1.0, fields, {shapes[0], shapes[0], shapes[0]}),
               std::logic_error);
  EXPECT_THROW(io::write_snapshot_file(out, 2, 1.0, fields, {shapes[0]}), std::logic_error);
}

TEST(ResultFileParticles, QuadrilateralMeshKeepsItsFixedGeometryAndTakesVectorFields) {
  TempDir dir("quad_vector");
  const auto path = dir.path() / "result.h5";
  io::Mesh mesh;  // one cell, the unit square
  mesh.nodes = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
  mesh.quads = {0, 1, 2, 3};
  mesh.field_shape = {1, 1};
  mesh.x = {0.5};
  mesh.y = {0.5};
  {
    io::ResultFile result(path, {"quad", "fv test", "{}"});
    result.write_mesh(mesh);
    result.write_snapshot(0.0, 0, {{"depth", "m", {1.0}}}, {});
    result.write_snapshot(mesh, 1.0, 5, {{"depth", "m", {2.0}}, {"u", "m/s", {1, 2, 3}, 3}}, {});
    EXPECT_THROW(result.write_snapshot(0.0, 0, {{"depth", "m", {1.0, 2.0}}}, {}), std::logic_error);
  }
  std::vector<long> shape;
  EXPECT_EQ(io::read_field(path, 1, "u", shape).values, (std::vector<double>{1, 2, 3}));
  EXPECT_EQ(shape, (std::vector<long>{1, 1, 3}));
  EXPECT_THROW(io::read_field(path, 1, "points", shape), std::out_of_range);
  const auto xdmf = read_text(dir.path() / "result.xdmf");
  EXPECT_EQ(tag_problem(xdmf), "") << xdmf;
  EXPECT_EQ(count(xdmf, "TopologyType=\"Quadrilateral\" NumberOfElements=\"1\""), 2);
  EXPECT_EQ(count(xdmf, "result.h5:/mesh/nodes"), 2);
  EXPECT_EQ(count(xdmf, "Polyvertex"), 0);
  EXPECT_EQ(count(xdmf, "Center=\"Cell\""), 3);
  EXPECT_EQ(
      count(xdmf, "AttributeType=\"Vector\" Center=\"Cell\">\n     <DataItem Dimensions=\"1 1 3\""),
      1)
      << xdmf;
}

namespace {

// A stand-in solver: particles (or one fixed quadrilateral cell) advancing by dt = 0.25;
// one particle leaves the domain at every step.
class FakeSimulation : public runtime::Simulation {
 public:
  FakeSimulation(io::Topology topology, long particles)
      : topology_(topology), particles_(particles) {}
  std::string summary() const override { return "fake"; }
  double time() const override { return time_; }
  long step_count() const override { return steps_; }
  double stable_time_step() const override { return 0.25; }
  void advance(double dt) override {
    time_ += dt;
    ++steps_;
    if (particles_ > 1) --particles_;
  }
  runtime::Diagnostics diagnostics() const override {
    return {{"mass", static_cast<double>(particles_)}};
  }
  io::Mesh mesh() const override {
    ++mesh_calls;
    if (topology_ == io::Topology::polyvertex) return particle_mesh(particles_, time_);
    io::Mesh mesh;
    mesh.nodes = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
    mesh.quads = {0, 1, 2, 3};
    mesh.field_shape = {1, 1};
    mesh.x = {0.5};
    mesh.y = {0.5};
    return mesh;
  }
  std::vector<runtime::Field> fields() const override {
    if (topology_ == io::Topology::polyvertex)
      return particle_fields(particles_, static_cast<int>(steps_));
    return {{"depth", "m", {time_}}};
  }
  bool state_is_finite() const override { return true; }
  void save_state(io::CheckpointWriter& out) const override {
    out.put("time", time_);
    out.put("steps", steps_);
    out.put("particles", particles_);
  }
  void load_state(const io::CheckpointReader& in) override {
    in.get("time", time_);
    in.get("steps", steps_);
    in.get("particles", particles_);
  }

  mutable int mesh_calls = 0;

 private:
  io::Topology topology_;
  long particles_;
  double time_ = 0.0;
  long steps_ = 0;
};

}  // namespace

TEST(ResultFileParticles, RunLoopWritesTheCurrentParticlesWithEverySnapshot) {
  TempDir dir("particles_run_loop");
  const auto path = dir.path() / "result.h5";
  FakeSimulation simulation(io::Topology::polyvertex, 5);
  runtime::RunObserver observer;
  {
    io::ResultFile result(path, {"particles", "fake", "{}"});
    // Snapshots at t = 0 (5 particles), 0.5 (2 steps: 3) and 1.0 (4 steps: 1).
    EXPECT_EQ(runtime::run_loop(simulation, result, {1.0, 0.5, {}}, observer, {}),
              runtime::RunOutcome::completed);
  }
  EXPECT_EQ(simulation.mesh_calls, 4);  // write_mesh, then each of the 3 snapshots
  const auto snapshots = io::list_snapshots(path);
  ASSERT_EQ(snapshots.size(), 3u);
  const std::vector<long> counts{5, 3, 1};
  for (int s = 0; s < 3; ++s) {
    SCOPED_TRACE("snapshot " + std::to_string(s));
    std::vector<long> shape;
    const auto points = io::read_field(path, s, "points", shape);
    EXPECT_EQ(shape, (std::vector<long>{counts[s], 3}));
    EXPECT_EQ(points.values, particle_mesh(counts[s], snapshots[s].time).nodes);
    io::read_field(path, s, "velocity", shape);
    EXPECT_EQ(shape, (std::vector<long>{counts[s], 3}));
    io::read_field(path, s, "pressure", shape);
    EXPECT_EQ(shape, (std::vector<long>{counts[s]}));
  }
  EXPECT_EQ(polyvertex_counts(read_text(dir.path() / "result.xdmf")), counts);
}

TEST(ResultFileParticles, RunLoopWritesAQuadrilateralMeshOnce) {
  TempDir dir("quad_run_loop");
  FakeSimulation simulation(io::Topology::quadrilateral, 0);
  runtime::RunObserver observer;
  {
    io::ResultFile result(dir.path() / "result.h5", {"quad", "fake", "{}"});
    runtime::run_loop(simulation, result, {1.0, 0.5, {}}, observer, {});
  }
  EXPECT_EQ(simulation.mesh_calls, 1);
  EXPECT_EQ(io::list_snapshots(dir.path() / "result.h5").size(), 3u);
}
