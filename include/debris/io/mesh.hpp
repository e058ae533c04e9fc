#pragma once
#include <string>
#include <vector>

namespace debris::io {

// Where a field's values live on an output mesh.
enum class Centring { cell, node };

// An unstructured quadrilateral mesh on the physical terrain, as ParaView reads it from the
// XDMF sidecar: finite-volume cells (values at cell centres), or the LGL nodes of the
// spectral subdomains joined into N x N quadrilaterals per subdomain (values at nodes).
struct Mesh {
  // Physical (x, y, z) positions of the mesh nodes, 3 per node.
  std::vector<double> nodes;
  // Quadrilaterals, 4 node indices each, counter-clockwise seen from above.
  std::vector<long> quads;
  Centring centring = Centring::cell;
  // Shape of every field array: {ny, nx} for cells, {subdomains, N + 1, N + 1} for nodes.
  std::vector<long> field_shape;
  // Bed coordinates (x along the bed, y across) of each field value, for profiles.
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

// One output field: values in the mesh's field_shape, row-major.
struct Field {
  std::string name;
  std::string units;
  std::vector<double> values;
};

}  // namespace debris::io
