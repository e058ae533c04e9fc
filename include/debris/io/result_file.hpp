#pragma once
// result.h5: the mesh, snapshots under /snapshots/<index>/, diagnostics time series and
// metadata; and result.xdmf beside it, which ParaView opens as a time series.
//
// A quadrilateral mesh is written once, under /mesh (nodes, quads, x, y). A polyvertex mesh
// (particles) moves and changes size, so its positions go with every snapshot, as
// /snapshots/<index>/points {n, 3}, and that snapshot's fields have n values (n x 3 for a
// vector field); /mesh then holds only its attributes. /mesh has the attributes "topology"
// ("quadrilateral" or "polyvertex") and "centring" ("cell" or "node").
#include <filesystem>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "debris/io/mesh.hpp"

namespace debris::io {

// Every HDF5 call of the process holds this lock, so a reader in one thread never sees a
// file another thread is half-way through writing.
std::mutex& hdf5_mutex();

struct Metadata {
  std::string run_id;
  std::string summary;   // model, solver, resolution
  std::string scenario;  // the scenario as JSON
};

// One value of a gauge: a named scalar time series with its units (e.g. the force on a
// boulder), recorded more often than snapshots.
struct Gauge {
  std::string name;
  std::string units;
  double value = 0;
};

struct SnapshotInfo {
  int index = 0;
  double time = 0.0;
  long step = 0;
  // The snapshot's fields, then its rigid bodies' as "boulders/<name>" (points, radius, ...).
  std::vector<std::string> fields;
};

class ResultFile {
 public:
  // Creates (or truncates) `path`; the XDMF sidecar is path with extension .xdmf.
  ResultFile(const std::filesystem::path& path, const Metadata& metadata);
  // Opens an existing result file to go on writing it (a run resumed from a checkpoint): its
  // mesh, snapshots and gauges are read back, the XDMF sidecars written again. Throws
  // std::runtime_error when it cannot be opened or is not a result file.
  struct Existing {};
  ResultFile(const std::filesystem::path& path, Existing);
  ~ResultFile();
  ResultFile(const ResultFile&) = delete;
  ResultFile& operator=(const ResultFile&) = delete;

  // Records the mesh's topology and centring; writes a quadrilateral mesh's geometry.
  // Throws std::logic_error for a polyvertex mesh that is not node-centred.
  void write_mesh(const Mesh& mesh);
  // Writes one snapshot, appends the diagnostics row, flushes, rewrites the XDMF sidecar.
  // For a quadrilateral mesh. Throws std::logic_error when a field does not match the mesh
  // (the message names the field), or when the mesh written is polyvertex.
  void write_snapshot(double time, long step, const std::vector<Field>& fields,
                      const std::vector<std::pair<std::string, double>>& diagnostics);
  // The same with the mesh of this snapshot: for a polyvertex mesh its positions are stored
  // with the snapshot and its particle count sets the fields' size; a quadrilateral mesh
  // must have the topology written by write_mesh and is not written again. Throws
  // std::logic_error when the mesh's topology differs from write_mesh's, when a polyvertex
  // mesh's field_shape is not {node_count()}, or when a field does not match.
  // `bodies` (optional): rigid bodies written with the snapshot under boulders/, with their
  // own sidecar result.boulders.xdmf (a Polyvertex of centres with the body fields).
  void write_snapshot(const Mesh& mesh, double time, long step, const std::vector<Field>& fields,
                      const std::vector<std::pair<std::string, double>>& diagnostics,
                      const BodySet* bodies = nullptr);
  // Appends one row of gauges to /gauges: a dataset per gauge (with its units) beside "time"
  // and "step", in the order of the first row, which later rows must repeat (std::logic_error
  // otherwise, nothing written). Flushed.
  void append_gauges(double time, long step, const std::vector<Gauge>& gauges);
  // Flushes and copies the file, as it now is, to `target` (a checkpoint's copy); the copy is
  // a consistent file. Throws std::runtime_error (e.g. no space left on device).
  void copy_to(const std::filesystem::path& target) const;
  int snapshot_count() const { return static_cast<int>(snapshots_.size()); }
  Topology topology() const { return topology_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  void append_diagnostics(double time, long step,
                          const std::vector<std::pair<std::string, double>>& diagnostics);
  // Writes the snapshot group; `points` (3 per particle) only for polyvertex.
  void write_snapshot_group(const std::vector<double>* points, const std::vector<long>& shape,
                            double time, long step, const std::vector<Field>& fields,
                            const std::vector<std::pair<std::string, double>>& diagnostics,
                            const BodySet* bodies);
  void write_bodies(long group, const BodySet& bodies);
  void write_xdmf() const;
  void write_bodies_xdmf() const;

  // What the XDMF sidecar needs of one snapshot.
  struct WrittenSnapshot {
    SnapshotInfo info;
    std::vector<long> shape;      // the fields' shape (without the vector component)
    std::vector<int> components;  // per field
    long body_count = -1;         // -1: no bodies written with it
    std::vector<std::string> body_fields;
    std::vector<int> body_components;
  };

  std::filesystem::path path_;
  long file_ = -1;  // hid_t
  Topology topology_ = Topology::quadrilateral;
  long node_count_ = 0, quad_count_ = 0;
  Centring centring_ = Centring::cell;
  std::vector<long> field_shape_;
  std::vector<WrittenSnapshot> snapshots_;
  std::vector<std::string> gauge_names_;
};

// Reading back (used by the daemon's ReadSnapshot and by tests).
// SnapshotInfo::fields lists the fields, then the bodies' datasets as "boulders/points",
// "boulders/<field>" (read_field reads them), but not a polyvertex snapshot's "points".
std::vector<SnapshotInfo> list_snapshots(const std::filesystem::path& path);
// Values and shape of one dataset of one snapshot, as stored: (rows, columns) of a cell
// field, {n} or {n, 3} of a particle field, {n, 3} of "points" (a polyvertex snapshot's
// particle positions, which read_field reads like a field). Field::components is 3 for a
// vector field and for points. Throws std::out_of_range when the snapshot or field does not
// exist.
Field read_field(const std::filesystem::path& path, int index, const std::string& name,
                 std::vector<long>& shape);
// A time series group of a result file ("/diagnostics" or "/gauges"): its datasets ("time",
// "step", then the named values, in the order recorded where the file keeps it), each with its
// units ("" where none were written). Empty when the group does not exist.
struct Series {
  std::string name, units;
  std::vector<double> values;
};
std::vector<Series> read_series(const std::filesystem::path& path, const std::string& group);
// The gauges of a result file as CSV: a header "time (s),step,<name> (<units>),..." in the
// order they were recorded, then one comma-separated row per record (17 significant digits).
// Empty header-only text when the run recorded none.
std::string gauges_csv(const std::filesystem::path& path);
// Writes `text` to `path` through a temporary file and a rename, so readers never see half.
void write_atomically(const std::filesystem::path& path, const std::string& text);
// The file's bytes, read under the HDF5 lock so that they form a consistent file.
std::string read_file_bytes(const std::filesystem::path& path);

// A standalone file with one snapshot's fields (debris fetch --snapshot), each field with
// its own shape (shapes[i] for fields[i]: a particle snapshot's scalar and vector fields
// differ). Throws std::logic_error when the counts or a field's size do not match.
void write_snapshot_file(const std::filesystem::path& path, int index, double time,
                         const std::vector<Field>& fields,
                         const std::vector<std::vector<long>>& shapes);

}  // namespace debris::io
