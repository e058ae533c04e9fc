#include "debris/io/result_file.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <tuple>

namespace debris::io {

std::mutex& hdf5_mutex() {
  // HDF5's own error printing is off: every failure is reported by an exception instead.
  static const bool quiet = H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr) >= 0;
  static std::mutex m;
  (void)quiet;
  return m;
}

namespace {

// The deepest entry of HDF5's error stack: the cause, e.g. the file driver's "file write
// failed: ... errno = 28, error message = 'No space left on device'".
std::string hdf5_cause() {
  std::string cause;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_DOWNWARD,
      [](unsigned, const H5E_error2_t* e, void* out) -> herr_t {
        if (e->desc) *static_cast<std::string*>(out) = e->desc;
        return 0;
      },
      &cause);
  // The driver's message carries the system's reason: keep that.
  const auto at = cause.find("error message = '");
  if (at != std::string::npos) {
    const auto start = at + 17, end = cause.find('\'', start);
    return cause.substr(start, end - start) + " (the disk may be full or the file unwritable)";
  }
  return cause.substr(0, cause.find('\n'));
}

[[noreturn]] void fail(const std::string& what) {
  const std::string cause = hdf5_cause();
  throw std::runtime_error("HDF5: " + what + " failed" + (cause.empty() ? "" : ": " + cause));
}

void check(herr_t status, const char* what) {
  if (status < 0) fail(what);
}

hid_t check_id(hid_t id, const std::string& what) {
  if (id < 0) fail(what);
  return id;
}

// Closes an HDF5 handle at scope exit.
struct Handle {
  hid_t id;
  herr_t (*close)(hid_t);
  Handle(hid_t i, herr_t (*c)(hid_t), const std::string& what) : id(check_id(i, what)), close(c) {}
  ~Handle() { close(id); }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  operator hid_t() const { return id; }
};

void write_string_attribute(hid_t object, const char* name, const std::string& value) {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose, "string type");
  check(H5Tset_size(type, std::max<size_t>(value.size(), 1)), "set string size");
  Handle space(H5Screate(H5S_SCALAR), H5Sclose, "scalar space");
  Handle attr(H5Acreate2(object, name, type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose, name);
  check(H5Awrite(attr, type, value.empty() ? "" : value.data()), name);
}

std::string read_string_attribute(hid_t object, const char* name) {
  Handle attr(H5Aopen(object, name, H5P_DEFAULT), H5Aclose, name);
  Handle type(H5Aget_type(attr), H5Tclose, "attribute type");
  std::string value(H5Tget_size(type), '\0');
  check(H5Aread(attr, type, value.data()), name);
  return value.substr(0, value.find('\0'));
}

template <typename T>
void write_scalar_attribute(hid_t object, const char* name, hid_t type, T value) {
  Handle space(H5Screate(H5S_SCALAR), H5Sclose, "scalar space");
  Handle attr(H5Acreate2(object, name, type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose, name);
  check(H5Awrite(attr, type, &value), name);
}

template <typename T>
T read_scalar_attribute(hid_t object, const char* name, hid_t type) {
  T value{};
  Handle attr(H5Aopen(object, name, H5P_DEFAULT), H5Aclose, name);
  check(H5Aread(attr, type, &value), name);
  return value;
}

void write_dataset(hid_t parent, const std::string& name, const std::vector<hsize_t>& dims,
                   const double* data) {
  Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose,
               "dataspace " + name);
  // A name with a path ("boulders/radius") creates its groups.
  Handle links(H5Pcreate(H5P_LINK_CREATE), H5Pclose, "link properties");
  check(H5Pset_create_intermediate_group(links, 1), "intermediate groups");
  Handle set(
      H5Dcreate2(parent, name.c_str(), H5T_IEEE_F64LE, space, links, H5P_DEFAULT, H5P_DEFAULT),
      H5Dclose, "create " + name);
  check(H5Dwrite(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), name.c_str());
}

// Appends one value to an extendible 1D dataset, creating it on first use.
void append_value(hid_t group, const std::string& name, double value) {
  if (H5Lexists(group, name.c_str(), H5P_DEFAULT) <= 0) {
    hsize_t dims = 0, maxdims = H5S_UNLIMITED, chunk = 256;
    Handle space(H5Screate_simple(1, &dims, &maxdims), H5Sclose, "dataspace " + name);
    Handle props(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, "properties");
    check(H5Pset_chunk(props, 1, &chunk), "set chunk");
    Handle set(
        H5Dcreate2(group, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, props, H5P_DEFAULT),
        H5Dclose, "create " + name);
  }
  Handle set(H5Dopen2(group, name.c_str(), H5P_DEFAULT), H5Dclose, "open " + name);
  hsize_t size = 0;
  {
    Handle space(H5Dget_space(set), H5Sclose, "space");
    H5Sget_simple_extent_dims(space, &size, nullptr);
  }
  hsize_t new_size = size + 1;
  check(H5Dset_extent(set, &new_size), "extend");
  Handle file_space(H5Dget_space(set), H5Sclose, "space");
  hsize_t start = size, count = 1;
  check(H5Sselect_hyperslab(file_space, H5S_SELECT_SET, &start, nullptr, &count, nullptr),
        "select");
  Handle memory_space(H5Screate_simple(1, &count, nullptr), H5Sclose, "memory space");
  check(H5Dwrite(set, H5T_NATIVE_DOUBLE, memory_space, file_space, H5P_DEFAULT, &value), "append");
}

std::string snapshot_group(int index) { return "/snapshots/" + std::to_string(index); }

// The dataset of a polyvertex snapshot's particle positions.
constexpr const char* points_name = "points";
constexpr const char* bodies_name = "boulders";

// A field as the dataset <group>/<name> of shape `dims` (+ its components), with its units and
// components as attributes.
void write_field(hid_t group, const Field& field, std::vector<hsize_t> dims) {
  if (field.components != 1) dims.push_back(static_cast<hsize_t>(field.components));
  write_dataset(group, field.name, dims, field.values.data());
  Handle set(H5Dopen2(group, field.name.c_str(), H5P_DEFAULT), H5Dclose, field.name);
  write_string_attribute(set, "units", field.units);
  if (field.components != 1)
    write_scalar_attribute(set, "components", H5T_NATIVE_INT, field.components);
}

// The start of an XDMF document holding the temporal collection `name`.
void xdmf_begin(std::ostringstream& x, const char* name) {
  x.precision(17);
  x << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n"
    << "  <Grid Name=\"" << name << "\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
}

// An XDMF Polyvertex of n points whose positions are the dataset <group>/points.
void write_xdmf_points(std::ostream& x, const std::string& h5, const std::string& group, long n) {
  x << "    <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n
    << "\" NodesPerElement=\"1\"/>\n"
    << "    <Geometry GeometryType=\"XYZ\">\n"
    << "     <DataItem Dimensions=\"" << n << " 3\" NumberType=\"Float\" "
    << "Precision=\"8\" Format=\"HDF\">" << h5 << ':' << group << '/' << points_name
    << "</DataItem>\n"
    << "    </Geometry>\n";
}

const char* topology_name(Topology topology) {
  return topology == Topology::polyvertex ? "polyvertex" : "quadrilateral";
}

// The documented shape of a particle mesh (io/mesh.hpp).
void check_polyvertex(const Mesh& mesh) {
  if (mesh.centring != Centring::node)
    throw std::logic_error("a polyvertex mesh has node-centred fields");
  if (mesh.nodes.size() % 3 != 0)
    throw std::logic_error("a polyvertex mesh has 3 coordinates per particle, not " +
                           std::to_string(mesh.nodes.size()) + " values");
  if (!mesh.quads.empty()) throw std::logic_error("a polyvertex mesh has no quadrilaterals");
  if (mesh.field_shape != std::vector<long>{mesh.node_count()})
    throw std::logic_error("a polyvertex mesh's field_shape is {particle count} = {" +
                           std::to_string(mesh.node_count()) + "}");
}

// "n" or "rows columns ...", as XDMF writes Dimensions.
std::string dimensions(const std::vector<long>& shape) {
  std::string text;
  for (long n : shape) text += (text.empty() ? "" : " ") + std::to_string(n);
  return text;
}

// Closes the document and writes it atomically beside `h5` with the extension `extension`.
void xdmf_end(std::ostringstream& x, std::filesystem::path h5, const char* extension) {
  x << "  </Grid>\n </Domain>\n</Xdmf>\n";
  h5.replace_extension(extension);
  write_atomically(h5, x.str());
}

// A comma-separated list attribute ("fields") as names.
std::vector<std::string> read_names(hid_t object, const char* attribute) {
  std::vector<std::string> result;
  std::stringstream names(read_string_attribute(object, attribute));
  for (std::string name; std::getline(names, name, ',');) result.push_back(name);
  return result;
}

// Dimensions of the dataset `name` under `parent`.
std::vector<long> dataset_shape(hid_t parent, const std::string& name) {
  Handle set(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose, name);
  Handle space(H5Dget_space(set), H5Sclose, "space");
  hsize_t dims[H5S_MAX_RANK];
  const int rank = H5Sget_simple_extent_dims(space, dims, nullptr);
  return {dims, dims + std::max(rank, 0)};
}

int components_of(hid_t parent, const std::string& name) {
  Handle set(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose, name);
  return H5Aexists(set, "components") > 0
             ? read_scalar_attribute<int>(set, "components", H5T_NATIVE_INT)
             : 1;
}

// The number of snapshot groups /snapshots/0, 1, ... in `file`.
int snapshot_groups(hid_t file) {
  Handle group(H5Gopen2(file, "/snapshots", H5P_DEFAULT), H5Gclose, "group /snapshots");
  H5G_info_t group_info;
  check(H5Gget_info(group, &group_info), "group info");
  int count = 0;
  while (count < static_cast<int>(group_info.nlinks) &&
         H5Lexists(file, snapshot_group(count).c_str(), H5P_DEFAULT) > 0)
    ++count;
  return count;
}

// Time, step and fields of snapshot `index`; `bodies` (when given) gets its body fields.
SnapshotInfo read_snapshot_info(hid_t file, int index, std::vector<std::string>* bodies) {
  const auto name = snapshot_group(index);
  Handle snap(H5Gopen2(file, name.c_str(), H5P_DEFAULT), H5Gclose, name);
  SnapshotInfo info{index, read_scalar_attribute<double>(snap, "time", H5T_NATIVE_DOUBLE),
                    read_scalar_attribute<long>(snap, "step", H5T_NATIVE_LONG),
                    read_names(snap, "fields")};
  // The rigid bodies written with the snapshot, as fields "boulders/<name>".
  if (H5Lexists(snap, bodies_name, H5P_DEFAULT) > 0) {
    Handle group(H5Gopen2(snap, bodies_name, H5P_DEFAULT), H5Gclose, name + "/boulders");
    info.fields.push_back(std::string(bodies_name) + "/" + points_name);  // their centres
    for (const auto& field : read_names(group, "fields")) {
      info.fields.push_back(std::string(bodies_name) + "/" + field);
      if (bodies) bodies->push_back(field);
    }
  }
  return info;
}

}  // namespace

void write_atomically(const std::filesystem::path& path, const std::string& text) {
  auto tmp = path;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << text;
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  }
  std::filesystem::rename(tmp, path);
}

ResultFile::ResultFile(const std::filesystem::path& path, const Metadata& metadata) : path_(path) {
  std::lock_guard lock(hdf5_mutex());
  file_ = check_id(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT),
                   "create " + path.string());
  write_string_attribute(file_, "debris_version", DEBRIS_VERSION);
  write_string_attribute(file_, "run_id", metadata.run_id);
  write_string_attribute(file_, "summary", metadata.summary);
  write_string_attribute(file_, "scenario", metadata.scenario);
  Handle(H5Gcreate2(file_, "/snapshots", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
         "group /snapshots");
  Handle(H5Gcreate2(file_, "/diagnostics", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
         "group /diagnostics");
  check(H5Fflush(file_, H5F_SCOPE_GLOBAL), "flush");
}

ResultFile::ResultFile(const std::filesystem::path& path, Existing) : path_(path) {
  std::lock_guard lock(hdf5_mutex());
  file_ = check_id(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), "open " + path.string());
  try {
    Handle mesh(H5Gopen2(file_, "/mesh", H5P_DEFAULT), H5Gclose, "group /mesh");
    topology_ = read_string_attribute(mesh, "topology") == "polyvertex" ? Topology::polyvertex
                                                                        : Topology::quadrilateral;
    centring_ = read_string_attribute(mesh, "centring") == "cell" ? Centring::cell : Centring::node;
    if (topology_ == Topology::quadrilateral) {
      node_count_ = dataset_shape(mesh, "nodes").front();
      quad_count_ = dataset_shape(mesh, "quads").front();
      field_shape_ = dataset_shape(mesh, "x");
    }
    const int count = snapshot_groups(file_);
    for (int index = 0; index < count; ++index) {
      WrittenSnapshot written{{}, field_shape_, {}, -1, {}, {}};
      written.info = read_snapshot_info(file_, index, &written.body_fields);
      Handle snap(H5Gopen2(file_, snapshot_group(index).c_str(), H5P_DEFAULT), H5Gclose,
                  "snapshot group");
      if (topology_ == Topology::polyvertex)
        written.shape = {dataset_shape(snap, points_name).front()};
      const auto fields = read_names(snap, "fields");
      for (const auto& field : fields) written.components.push_back(components_of(snap, field));
      if (H5Lexists(snap, bodies_name, H5P_DEFAULT) > 0) {
        Handle bodies(H5Gopen2(snap, bodies_name, H5P_DEFAULT), H5Gclose, "boulders");
        written.body_count = dataset_shape(bodies, points_name).front();
        for (const auto& field : written.body_fields)
          written.body_components.push_back(components_of(bodies, field));
      }
      written.info.fields = fields;
      snapshots_.push_back(std::move(written));
    }
    if (H5Lexists(file_, "/gauges", H5P_DEFAULT) > 0) {
      Handle group(H5Gopen2(file_, "/gauges", H5P_DEFAULT), H5Gclose, "group /gauges");
      H5G_info_t info;
      check(H5Gget_info(group, &info), "group info");
      for (hsize_t k = 0; k < info.nlinks; ++k) {
        char link[1024];
        check(static_cast<herr_t>(H5Lget_name_by_idx(group, ".", H5_INDEX_CRT_ORDER, H5_ITER_INC, k,
                                                     link, sizeof link, H5P_DEFAULT)),
              "gauge name");
        const std::string name = link;
        if (name != "time" && name != "step") gauge_names_.push_back(name);
      }
    }
  } catch (...) {
    H5Fclose(file_);
    throw;
  }
  write_xdmf();
  if (std::any_of(snapshots_.begin(), snapshots_.end(),
                  [](const WrittenSnapshot& w) { return w.body_count >= 0; }))
    write_bodies_xdmf();
}

void ResultFile::copy_to(const std::filesystem::path& target) const {
  std::lock_guard lock(hdf5_mutex());
  check(H5Fflush(file_, H5F_SCOPE_GLOBAL), "flush");
  std::error_code ec;
  std::filesystem::copy_file(path_, target, std::filesystem::copy_options::overwrite_existing, ec);
  if (ec)
    throw std::runtime_error("cannot copy " + path_.string() + " to " + target.string() + ": " +
                             ec.message());
}

ResultFile::~ResultFile() {
  std::lock_guard lock(hdf5_mutex());
  if (file_ >= 0) H5Fclose(file_);
}

void ResultFile::write_mesh(const Mesh& mesh) {
  std::lock_guard lock(hdf5_mutex());
  if (mesh.topology == Topology::polyvertex) check_polyvertex(mesh);
  topology_ = mesh.topology;
  node_count_ = mesh.node_count();
  quad_count_ = mesh.quad_count();
  centring_ = mesh.centring;
  field_shape_ = mesh.field_shape;
  Handle group(H5Gcreate2(file_, "/mesh", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
               "group /mesh");
  write_string_attribute(group, "topology", topology_name(topology_));
  write_string_attribute(group, "centring", centring_ == Centring::cell ? "cell" : "node");
  if (topology_ == Topology::quadrilateral) {
    write_dataset(group, "nodes", {static_cast<hsize_t>(node_count_), 3}, mesh.nodes.data());
    {
      const hsize_t dims[2] = {static_cast<hsize_t>(quad_count_), 4};
      Handle space(H5Screate_simple(2, dims, nullptr), H5Sclose, "dataspace quads");
      Handle set(
          H5Dcreate2(group, "quads", H5T_STD_I64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
          H5Dclose, "create quads");
      check(H5Dwrite(set, H5T_NATIVE_LONG, H5S_ALL, H5S_ALL, H5P_DEFAULT, mesh.quads.data()),
            "quads");
    }
    const std::vector<hsize_t> shape(field_shape_.begin(), field_shape_.end());
    write_dataset(group, "x", shape, mesh.x.data());
    write_dataset(group, "y", shape, mesh.y.data());
  }
  // A polyvertex mesh's positions go with each snapshot (write_snapshot(mesh, ...)).
  check(H5Fflush(file_, H5F_SCOPE_GLOBAL), "flush");
}

void ResultFile::write_snapshot(double time, long step, const std::vector<Field>& fields,
                                const std::vector<std::pair<std::string, double>>& diagnostics) {
  std::lock_guard lock(hdf5_mutex());
  if (topology_ == Topology::polyvertex)
    throw std::logic_error("a polyvertex snapshot needs its mesh: write_snapshot(mesh, ...)");
  write_snapshot_group(nullptr, field_shape_, time, step, fields, diagnostics, nullptr);
}

void ResultFile::write_snapshot(const Mesh& mesh, double time, long step,
                                const std::vector<Field>& fields,
                                const std::vector<std::pair<std::string, double>>& diagnostics,
                                const BodySet* bodies) {
  std::lock_guard lock(hdf5_mutex());
  if (mesh.topology != topology_)
    throw std::logic_error(std::string("the snapshot's mesh is ") + topology_name(mesh.topology) +
                           ", the mesh written is " + topology_name(topology_));
  if (topology_ == Topology::quadrilateral) {
    // A quadrilateral mesh is fixed: the one write_mesh wrote.
    write_snapshot_group(nullptr, field_shape_, time, step, fields, diagnostics, bodies);
    return;
  }
  check_polyvertex(mesh);
  write_snapshot_group(&mesh.nodes, mesh.field_shape, time, step, fields, diagnostics, bodies);
}

void ResultFile::write_snapshot_group(
    const std::vector<double>* points, const std::vector<long>& shape, double time, long step,
    const std::vector<Field>& fields,
    const std::vector<std::pair<std::string, double>>& diagnostics, const BodySet* bodies) {
  // Every field is checked before anything is written: a mismatch leaves no half snapshot.
  long values = 1;
  for (long n : shape) values *= n;
  for (const auto& field : fields) {
    if (field.components != 1 && field.components != 3)
      throw std::logic_error("field " + field.name + " has " + std::to_string(field.components) +
                             " components (1 or 3)");
    if (static_cast<long>(field.values.size()) != values * field.components)
      throw std::logic_error("field " + field.name +
                             " does not match the mesh: " + std::to_string(field.values.size()) +
                             " values, " + std::to_string(values * field.components) + " expected");
    if (points && field.name == points_name)
      throw std::logic_error("field points: the name is taken by the particle positions");
    if (bodies && field.name == bodies_name)
      throw std::logic_error("field boulders: the name is taken by the bodies");
  }
  if (bodies) {
    if (bodies->centres.size() % 3 != 0)
      throw std::logic_error("bodies: 3 centre coordinates per body");
    for (const auto& field : bodies->fields) {
      if (field.components < 1 || field.components > 4 || field.components == 2)
        throw std::logic_error("body field " + field.name + " has " +
                               std::to_string(field.components) + " components (1, 3 or 4)");
      if (static_cast<long>(field.values.size()) != bodies->count() * field.components ||
          field.name == points_name)
        throw std::logic_error("body field " + field.name + " does not match the " +
                               std::to_string(bodies->count()) + " bodies");
    }
  }
  WrittenSnapshot written{{snapshot_count(), time, step, {}}, shape, {}, -1, {}, {}};
  auto& info = written.info;
  Handle group(
      H5Gcreate2(file_, snapshot_group(info.index).c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
      H5Gclose, "snapshot group");
  write_scalar_attribute(group, "time", H5T_NATIVE_DOUBLE, time);
  write_scalar_attribute(group, "step", H5T_NATIVE_LONG, step);
  if (points) {
    write_dataset(group, points_name, {static_cast<hsize_t>(values), 3}, points->data());
    Handle set(H5Dopen2(group, points_name, H5P_DEFAULT), H5Dclose, points_name);
    write_scalar_attribute(set, "components", H5T_NATIVE_INT, 3);
  }
  for (const auto& field : fields) {
    write_field(group, field, {shape.begin(), shape.end()});
    info.fields.push_back(field.name);
    written.components.push_back(field.components);
  }
  std::string names;
  for (const auto& field : info.fields) names += (names.empty() ? "" : ",") + field;
  write_string_attribute(group, "fields", names);
  if (bodies) {
    write_bodies(group, *bodies);
    written.body_count = bodies->count();
    for (const auto& field : bodies->fields) {
      written.body_fields.push_back(field.name);
      written.body_components.push_back(field.components);
    }
  }
  append_diagnostics(time, step, diagnostics);
  check(H5Fflush(file_, H5F_SCOPE_GLOBAL), "flush");
  snapshots_.push_back(std::move(written));
  write_xdmf();
  if (bodies) write_bodies_xdmf();
}

void ResultFile::write_bodies(long parent, const BodySet& bodies) {
  Handle group(H5Gcreate2(parent, bodies_name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
               "group boulders");
  const auto n = static_cast<hsize_t>(bodies.count());
  write_dataset(group, points_name, {n, 3}, bodies.centres.data());
  std::string names;
  for (const auto& field : bodies.fields) {
    write_field(group, field, {n});
    names += (names.empty() ? "" : ",") + field.name;
  }
  write_string_attribute(group, "fields", names);
}

void ResultFile::write_bodies_xdmf() const {
  // The bodies of every snapshot that has them: a Polyvertex of centres per time, their
  // fields as attributes (ParaView: Glyph, sphere, scale by radius with factor 2).
  const std::string h5 = path_.filename().string();
  std::ostringstream x;
  xdmf_begin(x, "boulders");
  for (const auto& s : snapshots_) {
    if (s.body_count < 0) continue;
    const std::string group = snapshot_group(s.info.index) + "/" + bodies_name;
    x << "   <Grid Name=\"boulders " << s.info.index << "\" GridType=\"Uniform\">\n"
      << "    <Time Value=\"" << s.info.time << "\"/>\n";
    write_xdmf_points(x, h5, group, s.body_count);
    for (std::size_t f = 0; f < s.body_fields.size(); ++f) {
      const int c = s.body_components[f];
      x << "    <Attribute Name=\"" << s.body_fields[f] << "\" AttributeType=\""
        << (c == 1   ? "Scalar"
            : c == 3 ? "Vector"
                     : "Matrix")
        << "\" Center=\"Node\">\n"
        << "     <DataItem Dimensions=\"" << s.body_count
        << (c == 1 ? std::string() : " " + std::to_string(c))
        << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << h5 << ':' << group << '/'
        << s.body_fields[f] << "</DataItem>\n    </Attribute>\n";
    }
    x << "   </Grid>\n";
  }
  xdmf_end(x, path_, ".boulders.xdmf");
}

void ResultFile::append_diagnostics(
    double time, long step, const std::vector<std::pair<std::string, double>>& diagnostics) {
  Handle group(H5Gopen2(file_, "/diagnostics", H5P_DEFAULT), H5Gclose, "group /diagnostics");
  append_value(group, "time", time);
  append_value(group, "step", static_cast<double>(step));
  for (const auto& [name, value] : diagnostics) append_value(group, name, value);
}

void ResultFile::append_gauges(double time, long step, const std::vector<Gauge>& gauges) {
  std::lock_guard lock(hdf5_mutex());
  if (gauge_names_.empty()) {
    // Links in creation order, so that the columns read back in the order recorded.
    Handle props(H5Pcreate(H5P_GROUP_CREATE), H5Pclose, "group properties");
    check(H5Pset_link_creation_order(props, H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED),
          "creation order");
    Handle group(H5Gcreate2(file_, "/gauges", H5P_DEFAULT, props, H5P_DEFAULT), H5Gclose,
                 "group /gauges");
    for (const auto& g : gauges) {
      if (g.name == "time" || g.name == "step" || g.name.find(',') != std::string::npos)
        throw std::logic_error("gauge name " + g.name + " is reserved or has a comma");
      gauge_names_.push_back(g.name);
    }
    append_value(group, "time", time);
    append_value(group, "step", static_cast<double>(step));
    for (const auto& g : gauges) {
      append_value(group, g.name, g.value);
      Handle set(H5Dopen2(group, g.name.c_str(), H5P_DEFAULT), H5Dclose, g.name);
      write_string_attribute(set, "units", g.units);
    }
    // Flushed at once, so that the file on disk is whole whenever the lock is free.
    check(H5Fflush(file_, H5F_SCOPE_GLOBAL), "flush");
    return;
  }
  bool same = gauges.size() == gauge_names_.size();
  for (std::size_t k = 0; same && k < gauges.size(); ++k) same = gauges[k].name == gauge_names_[k];
  if (!same) throw std::logic_error("the gauges differ from those of the first row");
  Handle group(H5Gopen2(file_, "/gauges", H5P_DEFAULT), H5Gclose, "group /gauges");
  append_value(group, "time", time);
  append_value(group, "step", static_cast<double>(step));
  for (const auto& g : gauges) append_value(group, g.name, g.value);
  check(H5Fflush(file_, H5F_SCOPE_GLOBAL), "flush");
}

void ResultFile::write_xdmf() const {
  const std::string h5 = path_.filename().string();
  std::ostringstream x;
  xdmf_begin(x, "run");
  const char* center = centring_ == Centring::cell ? "Cell" : "Node";
  for (const auto& written : snapshots_) {
    const auto& [s, shape, components] = std::tie(written.info, written.shape, written.components);
    x << "   <Grid Name=\"snapshot " << s.index << "\" GridType=\"Uniform\">\n"
      << "    <Time Value=\"" << s.time << "\"/>\n";
    if (topology_ == Topology::polyvertex) {
      // Particles: unconnected points, this snapshot's own positions.
      write_xdmf_points(x, h5, snapshot_group(s.index), shape.front());
    } else {
      x << "    <Topology TopologyType=\"Quadrilateral\" NumberOfElements=\"" << quad_count_
        << "\">\n     <DataItem Dimensions=\"" << quad_count_
        << " 4\" NumberType=\"Int\" Precision=\"8\" Format=\"HDF\">" << h5
        << ":/mesh/quads</DataItem>\n    </Topology>\n"
        << "    <Geometry GeometryType=\"XYZ\">\n"
        << "     <DataItem Dimensions=\"" << node_count_ << " 3\" NumberType=\"Float\" "
        << "Precision=\"8\" Format=\"HDF\">" << h5 << ":/mesh/nodes</DataItem>\n"
        << "    </Geometry>\n";
    }
    for (size_t f = 0; f < s.fields.size(); ++f) {
      const bool vector = components[f] == 3;
      x << "    <Attribute Name=\"" << s.fields[f] << "\" AttributeType=\""
        << (vector ? "Vector" : "Scalar") << "\" Center=\"" << center
        << "\">\n     <DataItem Dimensions=\"" << dimensions(shape) << (vector ? " 3" : "")
        << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << h5 << ':'
        << snapshot_group(s.index) << '/' << s.fields[f] << "</DataItem>\n    </Attribute>\n";
    }
    x << "   </Grid>\n";
  }
  xdmf_end(x, path_, ".xdmf");
}

std::vector<SnapshotInfo> list_snapshots(const std::filesystem::path& path) {
  std::lock_guard lock(hdf5_mutex());
  Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose,
              "open " + path.string());
  std::vector<SnapshotInfo> result;
  const int count = snapshot_groups(file);
  for (int index = 0; index < count; ++index)
    result.push_back(read_snapshot_info(file, index, nullptr));
  return result;
}

Field read_field(const std::filesystem::path& path, int index, const std::string& name,
                 std::vector<long>& shape) {
  std::lock_guard lock(hdf5_mutex());
  Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose,
              "open " + path.string());
  const auto location = snapshot_group(index) + "/" + name;
  if (H5Lexists(file, snapshot_group(index).c_str(), H5P_DEFAULT) <= 0)
    throw std::out_of_range("no snapshot " + std::to_string(index));
  if (H5Lexists(file, location.c_str(), H5P_DEFAULT) <= 0)
    throw std::out_of_range("snapshot " + std::to_string(index) + " has no field " + name);
  Handle set(H5Dopen2(file, location.c_str(), H5P_DEFAULT), H5Dclose, location);
  Handle space(H5Dget_space(set), H5Sclose, "space");
  hsize_t dims[H5S_MAX_RANK];
  const int rank = H5Sget_simple_extent_dims(space, dims, nullptr);
  shape.assign(dims, dims + rank);
  hsize_t values = 1;
  for (int r = 0; r < rank; ++r) values *= dims[r];
  Field field{name, {}, std::vector<double>(values)};
  check(H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, field.values.data()),
        location.c_str());
  if (H5Aexists(set, "components") > 0)
    field.components = read_scalar_attribute<int>(set, "components", H5T_NATIVE_INT);
  return field;
}

std::vector<Series> read_series(const std::filesystem::path& path, const std::string& name) {
  std::lock_guard lock(hdf5_mutex());
  Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose,
              "open " + path.string());
  std::vector<Series> series;
  if (H5Lexists(file, name.c_str(), H5P_DEFAULT) <= 0) return series;
  Handle group(H5Gopen2(file, name.c_str(), H5P_DEFAULT), H5Gclose, "group " + name);
  H5G_info_t info;
  check(H5Gget_info(group, &info), "group info");
  // The order of creation where the group tracks it (/gauges), else by name.
  unsigned flags = 0;
  {
    Handle props(H5Gget_create_plist(group), H5Pclose, "group properties");
    check(H5Pget_link_creation_order(props, &flags), "creation order");
  }
  const H5_index_t index = (flags & H5P_CRT_ORDER_TRACKED) ? H5_INDEX_CRT_ORDER : H5_INDEX_NAME;
  for (hsize_t k = 0; k < info.nlinks; ++k) {
    const ssize_t length =
        H5Lget_name_by_idx(group, ".", index, H5_ITER_INC, k, nullptr, 0, H5P_DEFAULT);
    if (length < 0) fail("name of " + name + " entry " + std::to_string(k));
    std::string entry(static_cast<std::size_t>(length), '\0');
    H5Lget_name_by_idx(group, ".", index, H5_ITER_INC, k, entry.data(), entry.size() + 1,
                       H5P_DEFAULT);
    Handle set(H5Dopen2(group, entry.c_str(), H5P_DEFAULT), H5Dclose, entry);
    Series s{entry, H5Aexists(set, "units") > 0 ? read_string_attribute(set, "units") : "", {}};
    hsize_t size = 0;
    {
      Handle space(H5Dget_space(set), H5Sclose, "space");
      H5Sget_simple_extent_dims(space, &size, nullptr);
    }
    s.values.resize(size);
    if (size > 0)
      check(H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, s.values.data()),
            entry.c_str());
    series.push_back(std::move(s));
  }
  return series;
}

std::string gauges_csv(const std::filesystem::path& path) {
  const auto columns = read_series(path, "/gauges");
  if (columns.empty()) return "time (s),step\n";
  std::ostringstream csv;
  csv.precision(17);
  for (std::size_t c = 0; c < columns.size(); ++c) {
    const auto& [name, units, values] = columns[c];
    const std::string shown = name == "time" ? "s" : units;
    csv << (c ? "," : "") << name << (shown.empty() ? "" : " (" + shown + ")");
  }
  csv << '\n';
  const std::size_t rows = columns.front().values.size();
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t c = 0; c < columns.size(); ++c)
      csv << (c ? "," : "") << (r < columns[c].values.size() ? columns[c].values[r] : std::nan(""));
    csv << '\n';
  }
  return csv.str();
}

std::string read_file_bytes(const std::filesystem::path& path) {
  std::lock_guard lock(hdf5_mutex());
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::out_of_range("no file " + path.string());
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

void write_snapshot_file(const std::filesystem::path& path, int index, double time,
                         const std::vector<Field>& fields,
                         const std::vector<std::vector<long>>& shapes) {
  if (shapes.size() != fields.size())
    throw std::logic_error(std::to_string(fields.size()) + " fields but " +
                           std::to_string(shapes.size()) + " shapes");
  for (size_t f = 0; f < fields.size(); ++f) {
    long values = 1;
    for (long n : shapes[f]) values *= n;
    if (static_cast<long>(fields[f].values.size()) != values)
      throw std::logic_error("field " + fields[f].name + " has " +
                             std::to_string(fields[f].values.size()) + " values, its shape " +
                             std::to_string(values));
  }
  std::lock_guard lock(hdf5_mutex());
  Handle file(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose,
              "create " + path.string());
  write_scalar_attribute(file, "index", H5T_NATIVE_INT, index);
  write_scalar_attribute(file, "time", H5T_NATIVE_DOUBLE, time);
  for (size_t f = 0; f < fields.size(); ++f)
    write_dataset(file, fields[f].name, {shapes[f].begin(), shapes[f].end()},
                  fields[f].values.data());
}

}  // namespace debris::io
