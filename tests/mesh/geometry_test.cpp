#include "texsal/mesh/geometry.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "mesh/procedural.h"
#include "support/test_helpers.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/npy.h"

namespace texsal {
namespace {

Eigen::Vector3d at(const std::vector<float>& a, size_t row) {
  return {a[3 * row], a[3 * row + 1], a[3 * row + 2]};
}

TEST(Geometry, TetrahedronNormalsAreOutwardUnitVectors) {
  const TexturedMesh m = test::tetrahedron();
  const FaceGeometry g = compute_face_geometry(m.positions, m.faces);
  ASSERT_EQ(g.normals.size(), 12u);
  for (size_t f = 0; f < 4; ++f) {
    const Eigen::Vector3d n = at(g.normals, f), c = at(g.centers, f);
    EXPECT_NEAR(n.norm(), 1.0, 1e-6);
    // Regular tetrahedron centred at the origin: the normal is the centre direction.
    EXPECT_NEAR(n.dot(c.normalized()), 1.0, 1e-6);
    // Edge 2 sqrt(2): area sqrt(3)/4 * 8.
    EXPECT_NEAR(g.areas[f], 2.0 * std::sqrt(3.0), 1e-5);
  }
}

TEST(Geometry, CentersAndCornerVectorsFollowThePublishedLayout) {
  const TexturedMesh m = test::cube();
  const FaceGeometry g = compute_face_geometry(m.positions, m.faces);
  ASSERT_EQ(g.corners.size(), 9u * 12);
  for (size_t f = 0; f < 12; ++f) {
    const Eigen::Vector3d c = at(g.centers, f);
    Eigen::Vector3d sum = Eigen::Vector3d::Zero(), mean = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d v = m.position(m.faces[3 * f + k]).cast<double>();
      const Eigen::Vector3d corner(g.corners[9 * f + 3 * k], g.corners[9 * f + 3 * k + 1],
                                   g.corners[9 * f + 3 * k + 2]);
      EXPECT_NEAR((c + corner - v).norm(), 0.0, 1e-6);  // x0,y0,z0,x1,... = v_c - center
      sum += corner;
      mean += v / 3.0;
    }
    EXPECT_NEAR(sum.norm(), 0.0, 1e-6);
    EXPECT_NEAR((c - mean).norm(), 0.0, 1e-6);
    EXPECT_NEAR(g.areas[f], 0.5, 1e-7);
    // Cube faces are axis aligned and outward: the normal is +-e_i pointing away from (0.5,...).
    EXPECT_NEAR(at(g.normals, f).dot((c - Eigen::Vector3d::Constant(0.5)) * 2.0), 1.0, 1e-6);
  }
}

TEST(Geometry, NormalClampMatchesPytorch3d) {
  // |(v1-v0)x(v2-v0)| = 1e-8 < 1e-6: the normal has length 1e-8 / 1e-6 = 0.01. A zero-area face
  // gets the zero normal (no NaN).
  const std::vector<float> pos = {0, 0, 0, 1e-4f, 0, 0, 0, 1e-4f, 0, 2, 0, 0, 3, 0, 0};
  const std::vector<int32_t> faces = {0, 1, 2, 0, 3, 4};
  const FaceGeometry g = compute_face_geometry(pos, faces);
  EXPECT_NEAR(g.normals[2], 0.01, 1e-6);
  EXPECT_NEAR(at(g.normals, 0).head<2>().norm(), 0.0, 1e-12);
  EXPECT_NEAR(g.areas[0], 0.5e-8, 1e-13);
  EXPECT_EQ(at(g.normals, 1), Eigen::Vector3d::Zero());
  EXPECT_EQ(g.areas[1], 0.f);
}

TEST(Geometry, SphereAreaApproachesFourPiRSquared) {
  const TexturedMesh m = test::icosphere(5, 2.0);
  const FaceGeometry g = compute_face_geometry(m.positions, m.faces);
  double total = 0.0;
  for (float a : g.areas) total += a;
  const double exact = 4.0 * M_PI * 4.0;
  EXPECT_LT(total, exact);  // inscribed polyhedron
  EXPECT_NEAR(total / exact, 1.0, 2e-3);
}

TEST(Geometry, NormalizationUsesTheBoundingBoxCentreAndUnitRadius) {
  // Many points near one corner: the centroid would be there, the bbox centre is (1, 3, 5).
  std::vector<float> pos = {-1, 2, 0, 3, 4, 10};
  for (int i = 0; i < 50; ++i) pos.insert(pos.end(), {-0.9f, 2.1f, 0.1f});
  const Normalization n = network_normalization(pos);
  EXPECT_NEAR((n.center - Eigen::Vector3d(1, 3, 5)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(n.scale, 1.0 / std::sqrt(4.0 + 1.0 + 25.0), 1e-12);
  const std::vector<float> out = apply_normalization(pos, n);
  double rmax = 0.0;
  for (size_t v = 0; v < out.size() / 3; ++v) rmax = std::max(rmax, at(out, v).norm());
  EXPECT_NEAR(rmax, 1.0, 1e-6);
  EXPECT_NEAR(at(out, 0).x(), -2.0 / std::sqrt(30.0), 1e-7);
}

TEST(Geometry, NormalizationIsComputedInDouble) {
  // Far from the origin the bbox centre x = 100000.00390625 falls halfway between two floats: in
  // float the two x extremes would map to 0 and twice the radius; in double they are symmetric.
  const float x1 = 100000.0078125f;  // the next float after 100000
  const float y1 = 0.01f;
  const std::vector<float> pos = {100000.f, 0, 0, x1, y1, 0};
  const Normalization n = network_normalization(pos);
  EXPECT_EQ(n.center.x(), 100000.00390625);
  const std::vector<float> out = apply_normalization(pos, n);
  const double hx = 0.00390625, hy = 0.5 * static_cast<double>(y1), r = std::hypot(hx, hy);
  EXPECT_NEAR(out[0], -hx / r, 1e-6);
  EXPECT_NEAR(out[3], hx / r, 1e-6);
  EXPECT_NEAR(out[4], hy / r, 1e-6);
  EXPECT_NEAR(at(out, 1).norm(), 1.0, 1e-6);
}

TEST(Geometry, NormalizationOfDegenerateInput) {
  const Normalization empty = network_normalization({});
  EXPECT_EQ(empty.scale, 1.0);
  EXPECT_EQ(empty.center, Eigen::Vector3d::Zero());
  const Normalization point = network_normalization({2, 3, 4, 2, 3, 4});
  EXPECT_EQ(point.scale, 1.0);
  EXPECT_EQ(point.center, Eigen::Vector3d(2, 3, 4));
  EXPECT_EQ(apply_normalization({2, 3, 4}, point), (std::vector<float>{0, 0, 0}));
}

TEST(Geometry, RejectsFaceIndicesOutOfRange) {
  EXPECT_THROW(compute_face_geometry({0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 1, 3}), InvalidInputError);
  EXPECT_THROW(compute_face_geometry({0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, -1, 2}), InvalidInputError);
}

double max_abs_diff(const std::vector<float>& mine, const NpyArray& ref) {
  const std::vector<double> r = ref.as_double();
  EXPECT_EQ(r.size(), mine.size());
  double worst = 0.0;
  for (size_t i = 0; i < std::min(r.size(), mine.size()); ++i) {
    worst = std::max(worst, std::abs(mine[i] - r[i]));
  }
  return worst;
}

TEST(Geometry, MatchesTheSpotConformanceReference) {
  // The published dataset: normals from the positions as loaded, centers and corner vectors from
  // the normalised positions (docs/reference-network.md 3.1-3.3), float32.
  const std::string obj = test::corpus_mesh("keenan-crane/spot/spot_textured.obj");
  // The conformance vectors are part of the repository: missing ones fail, never skip.
  const std::string ref = test::reference_inputs() + "/";
  ASSERT_TRUE(test::file_exists(obj)) << obj;
  ASSERT_NE(ref, "/");
  const TexturedMesh m = test::read_obj_geometry(obj);
  const FaceGeometry raw = compute_face_geometry(m.positions, m.faces);
  const std::vector<float> p = apply_normalization(m.positions, network_normalization(m.positions));
  const FaceGeometry g = compute_face_geometry(p, m.faces);
  const NpyArray normals = read_npy(ref + "normals.npy");
  const NpyArray centers = read_npy(ref + "centers.npy");
  const NpyArray corners = read_npy(ref + "corners.npy");
  EXPECT_EQ(normals.shape, (std::vector<int64_t>{5856, 3}));
  EXPECT_EQ(corners.shape, (std::vector<int64_t>{5856, 9}));
  // float32 reference vs double computation rounded once: measured 1 ulp at 1 (1.2e-7).
  EXPECT_LE(max_abs_diff(raw.normals, normals), 5e-7);
  EXPECT_LE(max_abs_diff(g.centers, centers), 5e-7);
  EXPECT_LE(max_abs_diff(g.corners, corners), 5e-7);
}

}  // namespace
}  // namespace texsal
