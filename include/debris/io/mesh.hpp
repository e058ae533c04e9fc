#pragma once
#include <string>
#include <vector>

namespace debris::io {

// Where a field's values live on an output mesh.
enum class Centring { cell, node };

// How the mesh's nodes are joined into cells.
enum class Topology { quadrilateral, polyvertex };

// An output mesh, as ParaView reads it from the XDMF sidecar.
//
// quadrilateral: an unstructured quadrilateral mesh on the physical terrain, fixed for the
// whole run: finite-volume cells (values at cell centres), or the LGL nodes of the spectral
// subdomains joined into N x N quadrilaterals per subdomain (values at nodes).
//
// polyvertex: a point cloud of particles (SPH), which moves and whose particle count may
// change between snapshots (particles leaving the domain are removed): `nodes` holds the
// particle positions, `quads` is empty, centring is node, field_shape is {particle count},
// and x and y may be empty. Such a mesh belongs to one snapshot: the result file stores its
// positions with each snapshot (/snapshots/<index>/points, shape {particle count, 3}).
struct Mesh {
  Topology topology = Topology::quadrilateral;
  // Physical (x, y, z) positions of the mesh nodes (or particles), 3 per node.
  std::vector<double> nodes;
  // Quadrilaterals, 4 node indices each, counter-clockwise seen from above (empty for
  // polyvertex).
  std::vector<long> quads;
  Centring centring = Centring::cell;
  // Shape of every field array: {ny, nx} for cells, {subdomains, N + 1, N + 1} for nodes,
  // {particle count} for polyvertex.
  std::vector<long> field_shape;
  // Bed coordinates (x along the bed, y across) of each field value, for profiles (may be
  // empty for polyvertex).
  std::vector<double> x;
  std::vector<double> y;

  long node_count() const { return static_cast<long>(nodes.size() / 3); }
  long quad_count() const { return static_cast<long>(quads.size() / 4); }
  long value_count() const {
    long n = 1;
    for (long s : field_shape) n *= s;
    return n;
  }
};

// One output field: values in the mesh's field_shape, row-major. A vector field
// (components == 3) has value_count() * 3 values, the components of one value together
// (x0, y0, z0, x1, ...); it is stored with shape field_shape + {3}.
struct Field {
  std::string name;
  std::string units;
  std::vector<double> values;
  int components = 1;  // 1: scalar, 3: vector
};

// Rigid bodies written with a snapshot (the DEM boulders): their centres, 3 per body, and
// per-body fields of 1, 3 or 4 components (4: an orientation quaternion w, x, y, z), stored
// under /snapshots/<index>/boulders/ and shown through their own XDMF sidecar.
struct BodySet {
  std::vector<double> centres;
  std::vector<Field> fields;
  long count() const { return static_cast<long>(centres.size() / 3); }
};

}  // namespace debris::io
