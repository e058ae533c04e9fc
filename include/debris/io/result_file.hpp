#pragma once
// result.h5: the mesh, snapshots under /snapshots/<index>/, diagnostics time series and
// metadata; and result.xdmf beside it, which ParaView opens as a time series.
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

struct SnapshotInfo {
  int index = 0;
  double time = 0.0;
  long step = 0;
  std::vector<std::string> fields;
};

class ResultFile {
 public:
  // Creates (or truncates) `path`; the XDMF sidecar is path with extension .xdmf.
  ResultFile(const std::filesystem::path& path, const Metadata& metadata);
  ~ResultFile();
  ResultFile(const ResultFile&) = delete;
  ResultFile& operator=(const ResultFile&) = delete;

  void write_mesh(const Mesh& mesh);
  // Writes one snapshot, appends the diagnostics row, flushes, rewrites the XDMF sidecar.
  void write_snapshot(double time, long step, const std::vector<Field>& fields,
                      const std::vector<std::pair<std::string, double>>& diagnostics);
  int snapshot_count() const { return static_cast<int>(snapshots_.size()); }
  const std::filesystem::path& path() const { return path_; }

 private:
  void append_diagnostics(double time, long step,
                          const std::vector<std::pair<std::string, double>>& diagnostics);
  void write_xdmf() const;

  std::filesystem::path path_;
  long file_ = -1;  // hid_t
  long node_count_ = 0, quad_count_ = 0;
  Centring centring_ = Centring::cell;
  std::vector<long> field_shape_;
  std::vector<SnapshotInfo> snapshots_;
  std::vector<std::string> field_units_;
  std::vector<std::string> diagnostic_names_;
};

// Reading back (used by the daemon's ReadSnapshot and by tests).
std::vector<SnapshotInfo> list_snapshots(const std::filesystem::path& path);
// Values and shape (rows, columns) of one field of one snapshot; throws std::out_of_range
// when the snapshot or field does not exist.
Field read_field(const std::filesystem::path& path, int index, const std::string& name,
                 std::vector<long>& shape);
// The file's bytes, read under the HDF5 lock so that they form a consistent file.
std::string read_file_bytes(const std::filesystem::path& path);

// A standalone file with one snapshot's fields (debris fetch --snapshot).
void write_snapshot_file(const std::filesystem::path& path, int index, double time,
                         const std::vector<Field>& fields, const std::vector<long>& shape);

}  // namespace debris::io
