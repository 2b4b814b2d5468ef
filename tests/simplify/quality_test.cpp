// Quality report (quality.h) and the closest-point BVH (bvh.h).
#include <gtest/gtest.h>

#include <random>

#include "support/test_helpers.h"
#include "texsal/simplify/bvh.h"
#include "texsal/simplify/quality.h"

namespace texsal {
namespace {

TEST(QualityBvh, ClosestPointMatchesBruteForce) {
  const TexturedMesh m = test::icosphere(2);
  const TriangleBvh bvh(m.positions, m.faces);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d p(u(rng), u(rng), u(rng));
    double best = 1e30;
    for (int32_t f = 0; f < m.num_faces(); ++f) {
      const ClosestPoint c =
          closest_point_on_triangle(p, m.position(m.faces[3 * f]).cast<double>(),
                                    m.position(m.faces[3 * f + 1]).cast<double>(),
                                    m.position(m.faces[3 * f + 2]).cast<double>());
      best = std::min(best, c.distance_squared);
    }
    const ClosestPoint got = bvh.closest(p);
    ASSERT_GE(got.face, 0);
    EXPECT_NEAR(got.distance_squared, best, 1e-12) << i;
    EXPECT_NEAR(got.barycentric.sum(), 1.0, 1e-9);
  }
}

TEST(QualityBvh, ClosestPointOnTriangleRegions) {
  const Eigen::Vector3d a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  // Above the interior: straight down.
  ClosestPoint r = closest_point_on_triangle({0.25, 0.25, 2}, a, b, c);
  EXPECT_NEAR(r.distance_squared, 4.0, 1e-12);
  EXPECT_NEAR(r.barycentric[1], 0.25, 1e-12);
  // Beyond vertex b.
  r = closest_point_on_triangle({2, -1, 0}, a, b, c);
  EXPECT_NEAR(r.distance_squared, 2.0, 1e-12);
  EXPECT_NEAR(r.barycentric[1], 1.0, 1e-12);
  // Beyond the hypotenuse.
  r = closest_point_on_triangle({1, 1, 0}, a, b, c);
  EXPECT_NEAR(r.distance_squared, 0.5, 1e-12);
}

TEST(QualityReportTest, IdenticalMeshesHaveZeroError) {
  const TexturedMesh m = test::open_strip(8);
  const QualityReport q = measure_quality(m, m, std::vector<float>(m.num_faces(), 1.f));
  EXPECT_NEAR(q.hausdorff, 0.0, 1e-7);
  EXPECT_NEAR(q.rms, 0.0, 1e-7);
  EXPECT_NEAR(q.weighted_rms, 0.0, 1e-7);
  EXPECT_NEAR(q.color_rms, 0.0, 1e-7);
}

TEST(QualityReportTest, OffsetCopyGivesTheOffsetAsFractionOfDiagonal) {
  const TexturedMesh in = test::open_strip(4);  // 4 x 1 in z = 0, diagonal sqrt(17)
  TexturedMesh out = in;
  for (int32_t v = 0; v < out.num_vertices(); ++v) out.positions[3 * v + 2] = 0.1f;
  QualityOptions o;
  o.samples = 2000;
  const QualityReport q = measure_quality(in, out, {}, o);
  EXPECT_NEAR(q.diagonal, std::sqrt(17.0), 1e-6);
  EXPECT_NEAR(q.hausdorff, 0.1 / std::sqrt(17.0), 1e-6);
  EXPECT_NEAR(q.rms, 0.1 / std::sqrt(17.0), 1e-6);
  EXPECT_EQ(q.forward_samples, 2000 + in.num_vertices());
}

TEST(QualityReportTest, SaliencyWeightsTheErrorWhereItIs) {
  // Output lifted only over the second half (x >= 2): with saliency on the first half only, the
  // weighted error is far below the plain one.
  const TexturedMesh in = test::open_strip(4);
  TexturedMesh out = in;
  for (int32_t v = 0; v < out.num_vertices(); ++v)
    if (out.positions[3 * v] > 2.5f) out.positions[3 * v + 2] = 0.2f;
  std::vector<float> sal(in.num_faces(), 0.f);
  for (int32_t f = 0; f < 4; ++f) sal[f] = 1.f;  // quads 0 and 1: x in [0, 2]
  const QualityReport q = measure_quality(in, out, sal);
  EXPECT_GT(q.rms, 0.0);
  EXPECT_LT(q.weighted_rms, 0.5 * q.rms);
  EXPECT_THROW(measure_quality(in, out, std::vector<float>(3, 1.f)), std::exception);
}

TEST(QualityReportTest, ColourErrorOfADifferentMaterialColour) {
  TexturedMesh in = test::open_strip(2);
  Material red;
  red.base_color = {1.f, 0.f, 0.f, 1.f};
  in.materials = {red};
  in.face_materials.assign(in.num_faces(), 0);
  TexturedMesh out = in;
  out.materials[0].base_color = {0.f, 0.f, 0.f, 1.f};
  const QualityReport q = measure_quality(in, out);
  EXPECT_NEAR(q.color_rms, std::sqrt(1.0 / 3.0), 1e-6);  // one channel of three differs by 1
  EXPECT_NEAR(q.hausdorff, 0.0, 1e-7);
}

}  // namespace
}  // namespace texsal
