#pragma once
#include <string>
#include <vector>

namespace debris::io {

// A structured quadrilateral mesh of nx x ny cells. Node coordinates are physical
// (x, y, z) positions, so ParaView shows the field on the terrain.
struct StructuredMesh {
  int nx = 0;
  int ny = 0;
  // (ny + 1) * (nx + 1) nodes, x fastest, 3 coordinates each.
  std::vector<double> nodes;
  // Cell centres in the solver's (bed) coordinates.
  std::vector<double> x_centres;
  std::vector<double> y_centres;
};

// One cell-centred output field, values row-major with x fastest (index j * nx + i).
struct Field {
  std::string name;
  std::string units;
  std::vector<double> values;
};

}  // namespace debris::io
