// The spatial-index Gaussian averages against brute force, the LVJ suppression, the mesh size.
#include "texsal/saliency/surface_filters.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "support/test_helpers.h"

namespace texsal {
namespace {

TEST(SaliencyFilters, GaussianAveragesMatchBruteForce) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  const int n = 1500;
  std::vector<float> pts(3 * n), w(n), v(2 * n);
  for (int i = 0; i < n; ++i) {
    // Points on a bumpy sheet, two values each, positive weights.
    pts[3 * i] = u(rng);
    pts[3 * i + 1] = u(rng);
    pts[3 * i + 2] = 0.1f * std::sin(6.f * pts[3 * i]);
    w[i] = 0.5f + u(rng);
    v[2 * i] = u(rng);
    v[2 * i + 1] = pts[3 * i] * 10.f;
  }
  const std::vector<double> sigmas{0.02, 0.05};
  const std::vector<float> exact = gaussian_averages(pts, w, v, 2, sigmas, 2.0, 0.0);
  const std::vector<float> clustered = gaussian_averages(pts, w, v, 2, sigmas, 2.0, 0.25);
  double max_err = 0, max_cluster_err = 0;
  for (int i = 0; i < n; ++i) {
    for (size_t s = 0; s < sigmas.size(); ++s) {
      double num[2] = {0, 0}, den = 0;
      for (int j = 0; j < n; ++j) {
        double d2 = 0;
        for (int a = 0; a < 3; ++a) d2 += std::pow(double(pts[3 * j + a]) - pts[3 * i + a], 2);
        if (d2 >= 4 * sigmas[s] * sigmas[s]) continue;
        const double g = w[j] * std::exp(-d2 / (2 * sigmas[s] * sigmas[s]));
        den += g;
        num[0] += g * v[2 * j];
        num[1] += g * v[2 * j + 1];
      }
      for (int d = 0; d < 2; ++d) {
        const double ref = num[d] / den;
        max_err = std::max(max_err, std::fabs(exact[(i * 2 + s) * 2 + d] - ref));
        max_cluster_err =
            std::max(max_cluster_err, std::fabs(clustered[(i * 2 + s) * 2 + d] - ref));
      }
    }
  }
  EXPECT_LT(max_err, 1e-4);  // float positions and the exp table
  // Merging per sigma/4 cell moves weights slightly; values span [0, 10] here.
  EXPECT_LT(max_cluster_err, 0.15);
  EXPECT_GT(max_cluster_err, 0.0);  // it is an approximation, not a copy of the exact path
}

TEST(SaliencyFilters, SuppressionHandComputed) {
  // Path graph 0 - 1 - 2.
  const std::vector<int32_t> offsets{0, 1, 3, 4}, adjacency{1, 0, 2, 1};
  double factor = 0;
  // Normalised (1, 0, 0.5): the other local maximum is face 2 (0.5 >= 0): factor (1 - .5)^2.
  std::vector<float> r = normalize_and_suppress({3, 1, 2}, offsets, adjacency, &factor);
  EXPECT_DOUBLE_EQ(factor, 0.25);
  EXPECT_FLOAT_EQ(r[0], 0.25f);
  EXPECT_FLOAT_EQ(r[1], 0.f);
  EXPECT_FLOAT_EQ(r[2], 0.125f);
  // One peak only: factor 1, the map is just normalised.
  r = normalize_and_suppress({0, 4, 2}, offsets, adjacency, &factor);
  EXPECT_DOUBLE_EQ(factor, 1.0);
  EXPECT_FLOAT_EQ(r[2], 0.5f);
  // Constant map: zeros.
  r = normalize_and_suppress({2, 2, 2}, offsets, adjacency, &factor);
  EXPECT_EQ(r, (std::vector<float>{0, 0, 0}));
}

TEST(SaliencyFilters, InvariantDiameterOfACubeIsItsDiagonal) {
  EXPECT_NEAR(invariant_diameter(test::cube()), std::sqrt(3.0), 1e-6);
  EXPECT_NEAR(axis_aligned_diagonal(test::cube()), std::sqrt(3.0), 1e-6);
  EXPECT_EQ(invariant_diameter(TexturedMesh{}), 0.0);
}

}  // namespace
}  // namespace texsal
