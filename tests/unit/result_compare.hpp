#pragma once
// Bit-for-bit comparison of two result files: every snapshot's time, step and datasets (fields,
// particle positions, boulders), and the /diagnostics and /gauges series.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "debris/io/result_file.hpp"

namespace debris::test_support {

// Same bits (so that NaN equals NaN, and -0 differs from 0).
inline bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

// Diagnostics that measure the machine, not the flow (the speed of the last interaction loop):
// they differ between any two runs and are not compared.
inline bool is_measurement(const std::string& name) {
  return name == "pair_interactions_per_second";
}

inline void expect_same_results(const std::filesystem::path& a, const std::filesystem::path& b) {
  const auto snapshots_a = io::list_snapshots(a), snapshots_b = io::list_snapshots(b);
  ASSERT_EQ(snapshots_a.size(), snapshots_b.size());
  for (std::size_t k = 0; k < snapshots_a.size(); ++k) {
    const auto &sa = snapshots_a[k], &sb = snapshots_b[k];
    EXPECT_EQ(sa.step, sb.step) << "snapshot " << k;
    EXPECT_EQ(std::memcmp(&sa.time, &sb.time, sizeof sa.time), 0) << "snapshot " << k;
    ASSERT_EQ(sa.fields, sb.fields) << "snapshot " << k;
    std::vector<std::string> names = sa.fields;
    std::vector<long> shape;
    try {  // a particle snapshot's positions
      io::read_field(a, sa.index, "points", shape);
      names.push_back("points");
    } catch (const std::out_of_range&) {
    }
    for (const auto& name : names) {
      std::vector<long> shape_a, shape_b;
      const auto fa = io::read_field(a, sa.index, name, shape_a);
      const auto fb = io::read_field(b, sb.index, name, shape_b);
      EXPECT_EQ(shape_a, shape_b) << "snapshot " << k << " " << name;
      EXPECT_TRUE(same_bits(fa.values, fb.values)) << "snapshot " << k << " " << name;
    }
  }
  for (const char* group : {"/diagnostics", "/gauges"}) {
    const auto series_a = io::read_series(a, group), series_b = io::read_series(b, group);
    ASSERT_EQ(series_a.size(), series_b.size()) << group;
    for (std::size_t k = 0; k < series_a.size(); ++k) {
      EXPECT_EQ(series_a[k].name, series_b[k].name) << group;
      if (is_measurement(series_a[k].name)) continue;
      EXPECT_TRUE(same_bits(series_a[k].values, series_b[k].values))
          << group << "/" << series_a[k].name << ": " << series_a[k].values.size() << " and "
          << series_b[k].values.size() << " values";
    }
  }
}

}  // namespace debris::test_support
