// Terrain surfaces and the ESRI ASCII grid reader (physics/depth-integrated.md section 6).
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "debris/terrain/surface.hpp"

namespace {
using namespace debris::terrain;

double rad(double deg) { return deg * M_PI / 180.0; }

TEST(Terrain, InclinedPlane) {
  const auto s = inclined_plane(rad(30));
  EXPECT_DOUBLE_EQ(s->inclination(1.0, 2.0), rad(30));
  EXPECT_EQ(s->curvature(1.0, 2.0), 0.0);
  EXPECT_EQ(s->elevation(1.0, 2.0), 0.0);
  const auto p = s->position(2.0, 0.5);
  EXPECT_NEAR(p[0], std::sqrt(3.0), 1e-15);
  EXPECT_EQ(p[1], 0.5);
  EXPECT_NEAR(p[2], -1.0, 1e-15);
}

TEST(Terrain, DefaultFlumeGeometry) {
  const double zeta0 = rad(31.4);
  const auto s = curved_flume(zeta0, 0.40, 0.06);
  EXPECT_DOUBLE_EQ(s->inclination(0.2, 0), zeta0);
  EXPECT_NEAR(s->inclination(0.43, 0), 0.5 * zeta0, 1e-15);  // mid-arc
  EXPECT_EQ(s->inclination(0.7, 0), 0.0);
  EXPECT_EQ(s->curvature(0.2, 0), 0.0);
  EXPECT_NEAR(s->curvature(0.43, 0), 9.13389, 1e-5);  // section 6 prints 6 digits
  EXPECT_NEAR(1.0 / s->curvature(0.43, 0), 0.109482, 1e-6);
  EXPECT_EQ(s->curvature(0.7, 0), 0.0);
}

TEST(Terrain, FlumePositionIsContinuousAndFollowsTheSlope) {
  const auto s = curved_flume(rad(31.4), 0.40, 0.06);
  for (double joint : {0.40, 0.46}) {
    const auto a = s->position(joint - 1e-9, 0.1), b = s->position(joint + 1e-9, 0.1);
    for (int d = 0; d < 3; ++d) EXPECT_NEAR(a[d], b[d], 3e-9);  // |dr/dx| = 1
  }
  // Bed-fitted x is arc length: |dr/dx| = 1 and dr/dx = (cos zeta, 0, -sin zeta).
  for (double x = 0.01; x < 1.0; x += 0.0137) {
    const double e = 1e-6;
    const auto a = s->position(x - e, 0), b = s->position(x + e, 0);
    const double zeta = s->inclination(x, 0);
    EXPECT_NEAR((b[0] - a[0]) / (2 * e), std::cos(zeta), 1e-6) << x;
    EXPECT_NEAR((b[2] - a[2]) / (2 * e), -std::sin(zeta), 1e-6) << x;
  }
  EXPECT_DOUBLE_EQ(s->position(0.8, 0)[2], s->position(1.0, 0)[2]);  // horizontal runout
}

const char* kGrid =
    "NCOLS 3\n"
    "nrows 2\n"
    "xllcenter 10.5\n"
    "YLLCORNER 20\n"
    "cellsize 1\n"
    "NODATA_value -9999\n"
    "1 2 3\n"
    "4 5 6\n";

TEST(Terrain, ParseAsciiGrid) {
  const AsciiGrid g = parse_ascii_grid(kGrid);
  EXPECT_EQ(g.ncols, 3);
  EXPECT_EQ(g.nrows, 2);
  EXPECT_DOUBLE_EQ(g.xllcorner, 10.0);
  EXPECT_DOUBLE_EQ(g.yllcorner, 20.0);
  EXPECT_TRUE(g.has_nodata);
  EXPECT_EQ(g.nodata, -9999);
  ASSERT_EQ(g.values.size(), 6u);
  EXPECT_EQ(g.values[0], 4);  // row 0 is the southernmost (the file's last line)
  EXPECT_EQ(g.values[3], 1);
  EXPECT_DOUBLE_EQ(g.x_max(), 13.0);
  // Bilinear between cell centres, clamped outside.
  EXPECT_DOUBLE_EQ(g.sample(10.5, 20.5), 4.0);
  EXPECT_DOUBLE_EQ(g.sample(11.0, 21.0), 0.25 * (4 + 5 + 1 + 2));
  EXPECT_DOUBLE_EQ(g.sample(0.0, 0.0), 4.0);
  EXPECT_DOUBLE_EQ(g.sample(99.0, 99.0), 3.0);
  const auto s = raster_surface(g);
  EXPECT_EQ(s->inclination(11, 21), 0.0);
  EXPECT_DOUBLE_EQ(s->elevation(11.0, 21.0), 3.0);
  EXPECT_DOUBLE_EQ(s->position(11.0, 21.0)[2], 3.0);
}

std::string error_of(const std::string& text) {
  try {
    parse_ascii_grid(text);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no error";
}

TEST(Terrain, AsciiGridErrors) {
  EXPECT_EQ(error_of("ncols 3\nnrows 2\ncellsize\n"),
            "ascii grid: line 3: expected 'cellsize <value>'");
  EXPECT_EQ(error_of("ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n4 5\n"),
            "ascii grid: expected 6 values, found 5");
  EXPECT_EQ(error_of("ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\n1 2 3\n"),
            "ascii grid: missing header 'cellsize'");
  EXPECT_EQ(error_of("ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 x\n4 5 6\n"),
            "ascii grid: line 6: bad value 'x'");
  EXPECT_EQ(error_of("ncols 3\nnrows 2\nfoo 1\n"), "ascii grid: line 3: unknown header key 'foo'");
  EXPECT_EQ(error_of("ncols 0\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n"),
            "ascii grid: 'ncols' must be a positive integer");
}

TEST(Terrain, NodataIsAnErrorForATerrainRaster) {
  AsciiGrid g = parse_ascii_grid(
      "ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\nnodata_value -1\n1 -1\n3 4\n");
  try {
    raster_surface(g);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("NODATA value at column 1, row 0"), std::string::npos)
        << e.what();
  }
}

}  // namespace
