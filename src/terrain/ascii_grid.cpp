// ESRI ASCII grid (.asc) reader and bilinear sampling.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>

#include "debris/terrain/surface.hpp"

namespace debris::terrain {
namespace {

std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

[[noreturn]] void fail(const std::string& what) {
  throw std::invalid_argument("ascii grid: " + what);
}
[[noreturn]] void fail_at(int line, const std::string& what) {
  fail("line " + std::to_string(line) + ": " + what);
}

std::optional<double> parse_number(std::string_view token) {
  double value = 0;
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec != std::errc() || end != token.data() + token.size()) return std::nullopt;
  return value;
}

// Header keys in the order the format writes them; the reader accepts any order.
struct Header {
  std::optional<double> ncols, nrows, x, y, cellsize, nodata;
  bool x_is_centre = false, y_is_centre = false;
};

bool starts_header(std::string_view token) {
  return !token.empty() && std::isalpha(static_cast<unsigned char>(token.front()));
}

// One "key value" line; returns false if the line is not a header line.
bool read_header_line(const std::string& text, int line_no, Header& header) {
  std::istringstream in(text);
  std::string key, value, extra;
  if (!(in >> key) || !starts_header(key)) return false;
  const std::string k = lower(key);
  std::optional<double>* slot = nullptr;
  if (k == "ncols") slot = &header.ncols;
  else if (k == "nrows") slot = &header.nrows;
  else if (k == "xllcorner" || k == "xllcenter" || k == "xllcentre") {
    slot = &header.x;
    header.x_is_centre = k != "xllcorner";
  } else if (k == "yllcorner" || k == "yllcenter" || k == "yllcentre") {
    slot = &header.y;
    header.y_is_centre = k != "yllcorner";
  } else if (k == "cellsize") slot = &header.cellsize;
  else if (k == "nodata_value") slot = &header.nodata;
  else fail_at(line_no, "unknown header key '" + key + "'");
  const std::optional<double> number = (in >> value) ? parse_number(value) : std::nullopt;
  if (!number || (in >> extra)) fail_at(line_no, "expected '" + k + " <value>'");
  if (slot->has_value()) fail_at(line_no, "duplicate header key '" + k + "'");
  *slot = *number;
  return true;
}

int positive_count(const std::optional<double>& v, const char* key) {
  if (!v) fail(std::string("missing header '") + key + "'");
  if (!(*v >= 1) || *v != std::floor(*v) || *v > 1e8) {
    fail(std::string("'") + key + "' must be a positive integer");
  }
  return static_cast<int>(*v);
}

}  // namespace

AsciiGrid parse_ascii_grid(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  Header header;
  bool have_data_line = false;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    if (!read_header_line(line, line_no, header)) {
      have_data_line = true;
      break;
    }
  }
  AsciiGrid grid;
  grid.ncols = positive_count(header.ncols, "ncols");
  grid.nrows = positive_count(header.nrows, "nrows");
  if (!header.x) fail("missing header 'xllcorner' (or 'xllcenter')");
  if (!header.y) fail("missing header 'yllcorner' (or 'yllcenter')");
  if (!header.cellsize) fail("missing header 'cellsize'");
  if (!(*header.cellsize > 0) || !std::isfinite(*header.cellsize)) fail("'cellsize' must be > 0");
  grid.cellsize = *header.cellsize;
  grid.xllcorner = *header.x - (header.x_is_centre ? 0.5 * grid.cellsize : 0.0);
  grid.yllcorner = *header.y - (header.y_is_centre ? 0.5 * grid.cellsize : 0.0);
  grid.has_nodata = header.nodata.has_value();
  if (grid.has_nodata) grid.nodata = *header.nodata;

  // Values: the file's first row is the northernmost; store row 0 = southernmost.
  const std::size_t expected = static_cast<std::size_t>(grid.ncols) * grid.nrows;
  std::vector<double> file_order;
  file_order.reserve(expected);
  while (have_data_line) {
    std::istringstream tokens(line);
    std::string token;
    while (tokens >> token) {
      const std::optional<double> v = parse_number(token);
      if (!v) fail_at(line_no, "bad value '" + token + "'");
      file_order.push_back(*v);
    }
    have_data_line = static_cast<bool>(std::getline(in, line));
    ++line_no;
  }
  if (file_order.size() != expected) {
    fail("expected " + std::to_string(expected) + " values, found " +
         std::to_string(file_order.size()));
  }
  grid.values.resize(expected);
  for (int r = 0; r < grid.nrows; ++r) {
    std::copy_n(file_order.begin() + static_cast<std::ptrdiff_t>(r) * grid.ncols, grid.ncols,
                grid.values.begin() +
                    static_cast<std::ptrdiff_t>(grid.nrows - 1 - r) * grid.ncols);
  }
  return grid;
}

double AsciiGrid::sample(double x, double y) const {
  // Bilinear between cell centres, clamped at the outer half cell.
  const auto locate = [this](double s, double origin, int n, int& i0, double& w) {
    const double f = std::clamp((s - origin) / cellsize - 0.5, 0.0, double(n - 1));
    i0 = std::min(static_cast<int>(f), std::max(n - 2, 0));
    w = n > 1 ? f - i0 : 0.0;
  };
  int i0 = 0, j0 = 0;
  double wx = 0, wy = 0;
  locate(x, xllcorner, ncols, i0, wx);
  locate(y, yllcorner, nrows, j0, wy);
  const int i1 = std::min(i0 + 1, ncols - 1);
  const int j1 = std::min(j0 + 1, nrows - 1);
  const auto at = [this](int i, int j) { return values[static_cast<std::size_t>(j) * ncols + i]; };
  const double south = (1 - wx) * at(i0, j0) + wx * at(i1, j0);
  const double north = (1 - wx) * at(i0, j1) + wx * at(i1, j1);
  return (1 - wy) * south + wy * north;
}

}  // namespace debris::terrain
