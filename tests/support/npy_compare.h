// Comparison of texsal's network inputs with the reference .npy files.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "texsal/mesh/npy.h"

namespace texsal::test {

/// Max abs difference between two float arrays of the same shape; fails the test if shapes differ.
inline double max_abs_diff(const NpyArray& a, const NpyArray& b) {
  EXPECT_EQ(a.shape, b.shape);
  if (a.shape != b.shape) return INFINITY;
  const std::vector<double> x = a.as_double(), y = b.as_double();
  double m = 0;
  for (size_t i = 0; i < x.size(); ++i) m = std::max(m, std::abs(x[i] - y[i]));
  return m;
}

/// Number of rows (of width shape[1]) that differ as multisets.
inline long rows_differing_as_sets(const NpyArray& a, const NpyArray& b) {
  EXPECT_EQ(a.shape, b.shape);
  if (a.shape != b.shape || a.shape.size() != 2) return -1;
  const int64_t n = a.shape[0], w = a.shape[1];
  const std::vector<int64_t> x = a.as_int64(), y = b.as_int64();
  long bad = 0;
  for (int64_t r = 0; r < n; ++r) {
    std::vector<int64_t> p(x.begin() + r * w, x.begin() + (r + 1) * w);
    std::vector<int64_t> q(y.begin() + r * w, y.begin() + (r + 1) * w);
    std::sort(p.begin(), p.end());
    std::sort(q.begin(), q.end());
    bad += p != q;
  }
  return bad;
}

/// Expects every file of the reference inputs folder to match `dir`'s: floats within `tol`,
/// neighbors exactly, ring rows equal as multisets.
inline void expect_matches_reference(const std::string& dir, const std::string& ref, double tol) {
  for (const char* name : {"centers", "normals", "corners", "uv_grid", "texture"}) {
    const NpyArray mine = read_npy(dir + "/" + name + ".npy");
    const NpyArray theirs = read_npy(ref + "/" + name + ".npy");
    EXPECT_EQ(mine.dtype, theirs.dtype) << name;
    EXPECT_LE(max_abs_diff(mine, theirs), tol) << name;
  }
  const NpyArray n_mine = read_npy(dir + "/neighbors.npy");
  const NpyArray n_ref = read_npy(ref + "/neighbors.npy");
  EXPECT_EQ(n_mine.dtype, n_ref.dtype);
  EXPECT_EQ(n_mine.shape, n_ref.shape);
  EXPECT_TRUE(n_mine.as_int64() == n_ref.as_int64()) << "neighbors differ (order matters)";
  for (const char* name : {"ring_1", "ring_2", "ring_3"}) {
    const NpyArray mine = read_npy(dir + "/" + name + ".npy");
    const NpyArray theirs = read_npy(ref + "/" + name + ".npy");
    EXPECT_EQ(mine.dtype, theirs.dtype) << name;
    EXPECT_EQ(rows_differing_as_sets(mine, theirs), 0) << name;
  }
}

}  // namespace texsal::test
