// Training-free predictors on generated meshes with a known answer, invariance, the texture-less
// fallback, and every shared mesh.
#include "texsal/saliency/classical.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <sstream>

#include "support/lat_long_sphere.h"
#include "support/test_helpers.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/geometry.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/saliency/metrics.h"

namespace texsal {
namespace {

const Eigen::Vector3d kBumpDir = Eigen::Vector3d(1.0, 0.3, 0.2).normalized();

// A unit icosphere with a smooth bump of height 0.15 and angular width 0.15 rad around kBumpDir.
TexturedMesh bumped_sphere(int level) {
  TexturedMesh m = test::icosphere(level, 1.0);
  for (int32_t v = 0; v < m.num_vertices(); ++v) {
    Eigen::Vector3d p = m.position(v).cast<double>().normalized();
    const double a = std::acos(std::max(-1.0, std::min(1.0, p.dot(kBumpDir))));
    p *= 1.0 + 0.15 * std::exp(-a * a / (2 * 0.15 * 0.15));
    for (int c = 0; c < 3; ++c) m.positions[3 * v + c] = static_cast<float>(p[c]);
  }
  return m;
}

double angle_to_bump(const TexturedMesh& m, int32_t f) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int k = 0; k < 3; ++k) c += m.position(m.face_vertex(f, k)).cast<double>();
  return std::acos(std::max(-1.0, std::min(1.0, c.normalized().dot(kBumpDir))));
}

int32_t argmax(const std::vector<float>& v) {
  return static_cast<int32_t>(std::max_element(v.begin(), v.end()) - v.begin());
}

TEST(ClassicalSaliency, ParseMethodNames) {
  EXPECT_EQ(parse_saliency_method("geometry"), SaliencyMethod::kGeometry);
  EXPECT_EQ(parse_saliency_method("texture"), SaliencyMethod::kTexture);
  EXPECT_EQ(parse_saliency_method("classical"), SaliencyMethod::kClassical);
  try {
    parse_saliency_method("network2");
    FAIL() << "no throw";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("network2"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("geometry, texture or classical"), std::string::npos);
  }
}

TEST(ClassicalSaliency, BumpOnSphereIsTheGeometricPeak) {
  const TexturedMesh m = bumped_sphere(5);
  const GeometrySaliency g = geometry_saliency(m);
  ASSERT_EQ(g.face.size(), static_cast<size_t>(m.num_faces()));
  EXPECT_FLOAT_EQ(*std::max_element(g.face.begin(), g.face.end()), 1.f);
  EXPECT_FLOAT_EQ(*std::min_element(g.face.begin(), g.face.end()), 0.f);
  // The peak is on the bump (within 2.5 bump widths), and the bump region outweighs the rest.
  EXPECT_LT(angle_to_bump(m, argmax(g.face)), 0.375);
  double near = 0, far = 0;
  int n_near = 0, n_far = 0;
  for (int32_t f = 0; f < m.num_faces(); ++f) {
    if (angle_to_bump(m, f) < 0.45) {
      near += g.face[f];
      ++n_near;
    } else if (angle_to_bump(m, f) > 0.8) {
      far += g.face[f];
      ++n_far;
    }
  }
  EXPECT_GT(near / n_near, 5 * far / n_far) << near / n_near << " vs " << far / n_far;
  // epsilon = 0.3 % of the invariant diameter: 2 x (1.15 - small centroid offset).
  EXPECT_NEAR(g.epsilon, 0.003 * 2.0 * 1.15, 0.003 * 2.0 * 0.05);
}

// A flat grid of n x n quads in z = 0 with planar UVs, one material with a 128^2 image that is
// uniform grey except for a black/white checker in the square [0.6, 0.75] x [0.2, 0.35] of UV.
TexturedMesh patch_plane(int n) {
  TexturedMesh m;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      m.positions.insert(m.positions.end(),
                         {static_cast<float>(i) / n, static_cast<float>(j) / n, 0.f});
      m.uvs.insert(m.uvs.end(), {static_cast<float>(i) / n, static_cast<float>(j) / n});
    }
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i, b = a + 1, c = a + n + 2, d = a + n + 1;
      m.faces.insert(m.faces.end(), {a, b, c, a, c, d});
    }
  m.face_uvs = m.faces;
  m.images.push_back(test::make_image(128, 128, [](int x, int y) -> unsigned {
    // Row 0 is the top (v = 1): v = 1 - (y + 0.5) / 128.
    const double u = (x + 0.5) / 128, v = 1 - (y + 0.5) / 128;
    if (u > 0.6 && u < 0.75 && v > 0.2 && v < 0.35) return ((x / 4 + y / 4) % 2) ? 0xffffffu : 0u;
    return 0x808080u;
  }));
  Material mat;
  mat.name = "patch";
  mat.base_color_image = 0;
  m.materials.push_back(mat);
  m.face_materials.assign(m.num_faces(), 0);
  m.source_path = "patch_plane";
  return m;
}

TEST(ClassicalSaliency, TexturePatchIsTheTexturePeak) {
  const TexturedMesh m = patch_plane(60);
  const SaliencyPrediction p = predict_classical(m, SaliencyMethod::kTexture);
  EXPECT_EQ(p.method_used, SaliencyMethod::kTexture);
  EXPECT_TRUE(p.warnings.empty());
  ASSERT_EQ(p.values.size(), static_cast<size_t>(m.num_faces()));
  const FaceGeometry geo = compute_face_geometry(m.positions, m.faces);
  // Every face in the top 2 % lies on the patch or within 0.05 of it (the surround ring).
  std::vector<int32_t> order(m.num_faces());
  for (int32_t f = 0; f < m.num_faces(); ++f) order[f] = f;
  std::sort(order.begin(), order.end(),
            [&](int32_t a, int32_t b) { return p.values[a] > p.values[b]; });
  for (int k = 0; k < m.num_faces() / 50; ++k) {
    const float x = geo.centers[3 * order[k]], y = geo.centers[3 * order[k] + 1];
    EXPECT_TRUE(x > 0.55f && x < 0.8f && y > 0.15f && y < 0.4f) << k << ": " << x << "," << y;
  }
  // Far from the patch the map is (near) zero.
  double far = 0;
  int n_far = 0;
  for (int32_t f = 0; f < m.num_faces(); ++f) {
    if (geo.centers[3 * f] < 0.4f) {
      far += p.values[f];
      ++n_far;
    }
  }
  EXPECT_LT(far / n_far, 0.01);
  // The mesh is mostly flat grey: texturedness is small but positive, so classical mixes little.
  EXPECT_GT(p.texturedness, 0.0);
  EXPECT_LT(p.texturedness, 0.5);
}

TEST(ClassicalSaliency, TexturelessMeshFallsBackToGeometryWithAWarning) {
  const TexturedMesh m = bumped_sphere(3);
  for (SaliencyMethod method : {SaliencyMethod::kTexture, SaliencyMethod::kClassical}) {
    const SaliencyPrediction p = predict_classical(m, method);
    EXPECT_EQ(p.method_used, SaliencyMethod::kGeometry);
    ASSERT_EQ(p.warnings.size(), 1u);
    EXPECT_NE(p.warnings[0].find("falls back to 'geometry'"), std::string::npos) << p.warnings[0];
    EXPECT_EQ(p.values, geometry_saliency(m).face);
  }
  const SaliencyPrediction g = predict_classical(m, SaliencyMethod::kGeometry);
  EXPECT_TRUE(g.warnings.empty());
  EXPECT_FALSE(has_surface_color(m));
}

TEST(ClassicalSaliency, ClassicalWeightFollowsTexturedness) {
  const TexturedMesh m = test::lat_long_sphere(60, 40, 128);
  const SaliencyPrediction c = predict_classical(m, SaliencyMethod::kClassical);
  EXPECT_EQ(c.method_used, SaliencyMethod::kClassical);
  EXPECT_GT(c.texturedness, 0.5);  // the generated texture is strongly coloured
  EXPECT_NEAR(c.texture_weight, 0.5 * c.texturedness, 1e-12);
  const std::vector<float> g = geometry_saliency(m).face;
  const std::vector<float> t = texture_saliency(m).face;
  // Both inputs correlate positively with the combination.
  EXPECT_GT(metric_cc(c.values, g).value, 0.3);
  EXPECT_GT(metric_cc(c.values, t).value, 0.3);
}

// Maps of a transformed copy: scale 37.5, rotation about a skew axis, translation.
TexturedMesh transformed(const TexturedMesh& m, double scale) {
  TexturedMesh out = m;
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(12.0, -3.0, 5.5);
  for (int32_t v = 0; v < m.num_vertices(); ++v) {
    const Eigen::Vector3d p = scale * (r * m.position(v).cast<double>()) + t;
    for (int c = 0; c < 3; ++c) out.positions[3 * v + c] = static_cast<float>(p[c]);
  }
  return out;
}

TEST(ClassicalSaliency, MapsAreInvariantToScaleAndRigidMotion) {
  TexturedMesh m = test::lat_long_sphere(80, 50, 256);
  const TexturedMesh moved = transformed(m, 37.5);
  for (SaliencyMethod method : {SaliencyMethod::kGeometry, SaliencyMethod::kTexture}) {
    const std::vector<float> a = predict_classical(m, method).values;
    const std::vector<float> b = predict_classical(moved, method).values;
    ASSERT_EQ(a.size(), b.size());
    double max_diff = 0, sum_diff = 0;
    for (size_t f = 0; f < a.size(); ++f) {
      max_diff = std::max(max_diff, static_cast<double>(std::fabs(a[f] - b[f])));
      sum_diff += std::fabs(a[f] - b[f]);
    }
    // Tolerance: float rounding of the moved positions and the axis-aligned clustering cells of
    // dense regions (surface_filters.h) change the sums slightly. Measured: CC 0.99988 / 0.99999,
    // mean |diff| 0.0010 / 0.0012, max |diff| 0.033 / 0.013 (geometry / texture).
    EXPECT_GT(metric_cc(a, b).value, 0.999) << saliency_method_name(method);
    EXPECT_LT(sum_diff / a.size(), 0.005) << saliency_method_name(method);
    EXPECT_LT(max_diff, 0.1) << saliency_method_name(method);
  }
  // Pure uniform scale (no rotation) is exact up to float rounding.
  TexturedMesh scaled = m;
  for (float& x : scaled.positions) x *= 8.f;  // a power of two: exact in float
  EXPECT_EQ(predict_classical(m, SaliencyMethod::kGeometry).values,
            predict_classical(scaled, SaliencyMethod::kGeometry).values);
}

TEST(ClassicalSaliency, EmptyMeshIsAnError) {
  TexturedMesh m;
  m.source_path = "empty.obj";
  EXPECT_THROW(predict_classical(m, SaliencyMethod::kGeometry), InvalidInputError);
}

std::vector<std::string> manifest_meshes() {
  std::vector<std::string> out;
  for (const test::ManifestMesh& m : test::manifest_meshes()) out.push_back(m.path);
  return out;
}

TEST(ClassicalSaliency, EverySharedMeshGetsAFiniteMapInUnitRange) {
  const std::vector<std::string> meshes = manifest_meshes();
  ASSERT_GE(meshes.size(), 16u);
  for (const std::string& rel : meshes) {
    const TexturedMesh m = load_mesh(test::corpus_mesh(rel));
    const SaliencyPrediction p = predict_classical(m, SaliencyMethod::kClassical);
    ASSERT_EQ(p.values.size(), static_cast<size_t>(m.num_faces())) << rel;
    float lo = 1, hi = 0;
    for (float v : p.values) {
      ASSERT_TRUE(std::isfinite(v)) << rel;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    EXPECT_GE(lo, 0.f) << rel;
    EXPECT_LE(hi, 1.f) << rel;
    EXPECT_FLOAT_EQ(hi, 1.f) << rel;  // a non-constant map is normalised to its maximum
    // Texture-less files fall back with one warning; textured ones use the combination.
    EXPECT_EQ(p.method_used == SaliencyMethod::kGeometry, !p.warnings.empty()) << rel;
  }
}

}  // namespace
}  // namespace texsal
