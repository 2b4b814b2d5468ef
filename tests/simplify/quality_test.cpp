// Quality report (quality.h) and the closest-point BVH (bvh.h).
#include <gtest/gtest.h>

#include <Eigen/Geometry>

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

TEST(QualityBvh, ClosestFacingPointSkipsTrianglesThatFaceAway) {
  const TexturedMesh m = test::icosphere(2);
  const TriangleBvh bvh(m.positions, m.faces);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  int differs = 0;
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector3d p(u(rng), u(rng), u(rng)), facing(u(rng), u(rng), u(rng));
    double best = 1e30, best_any = 1e30;
    for (int32_t f = 0; f < m.num_faces(); ++f) {
      const Eigen::Vector3d a = m.position(m.faces[3 * f]).cast<double>(),
                            b = m.position(m.faces[3 * f + 1]).cast<double>(),
                            c = m.position(m.faces[3 * f + 2]).cast<double>();
      const double d = closest_point_on_triangle(p, a, b, c).distance_squared;
      best_any = std::min(best_any, d);
      if ((b - a).cross(c - a).dot(facing) > 0) best = std::min(best, d);
    }
    const ClosestPoint got = bvh.closest_facing(p, facing);
    ASSERT_GE(got.face, 0);
    EXPECT_NEAR(got.distance_squared, best, 1e-12) << i;
    differs += best > best_any + 1e-9;
  }
  EXPECT_GT(differs, 50);  // the constraint mattered for many of the points
  EXPECT_EQ(bvh.closest_facing({0, 0, 0}, Eigen::Vector3d::Zero()).face, -1);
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

TEST(QualityReportTest, ColourIsTheSameSurfacesAtSharedVerticesAndOnTwoSidedSheets) {
  // A strip red on its left half and green on its right, with a blue back layer on the same
  // vertices (reversed faces). Against itself the colour error is 0: a vertex on the material
  // boundary, or a point of the sheet, lies on several faces at distance 0, and the closest
  // point must be on the sample's own side. Only area samples count (a vertex has no one colour).
  TexturedMesh in = test::open_strip(2);
  Material red, green, blue;
  red.base_color = {1.f, 0.f, 0.f, 1.f};
  green.base_color = {0.f, 1.f, 0.f, 1.f};
  blue.base_color = {0.f, 0.f, 1.f, 1.f};
  in.materials = {red, green, blue};
  const int32_t nf = in.num_faces();
  in.face_materials.assign(nf, 0);
  for (int32_t f = nf / 2; f < nf; ++f) in.face_materials[f] = 1;
  for (int32_t f = 0; f < nf; ++f) {
    for (int c : {0, 2, 1}) in.faces.push_back(in.faces[3 * f + c]);
    if (!in.face_uvs.empty())
      for (int c : {0, 2, 1}) in.face_uvs.push_back(in.face_uvs[3 * f + c]);
    in.face_materials.push_back(2);
  }
  QualityOptions o;
  o.samples = 5000;
  QualityReport q = measure_quality(in, in, {}, o);
  EXPECT_NEAR(q.color_rms, 0.0, 1e-7);
  // Without the back layer, the back's samples see the front (red or green for blue): two
  // channels of three differ by 1 on half the samples.
  TexturedMesh front = in;
  front.faces.resize(3 * nf);
  if (!front.face_uvs.empty()) front.face_uvs.resize(3 * nf);
  front.face_materials.resize(nf);
  q = measure_quality(in, front, {}, o);
  EXPECT_NEAR(q.color_rms, std::sqrt(0.5 * 2.0 / 3.0), 0.02);
}

}  // namespace
}  // namespace texsal
