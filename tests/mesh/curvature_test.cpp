#include "texsal/mesh/curvature.h"

#include <gtest/gtest.h>

#include <cmath>

#include "mesh/procedural.h"
#include "support/test_helpers.h"

namespace texsal {
namespace {

constexpr double kPi = 3.14159265358979323846;

Curvature curvature_of(const TexturedMesh& m) {
  return compute_curvature(m, build_topology(m));
}

double total_defect(const Curvature& c) {
  double sum = 0.0;
  for (size_t v = 0; v < c.vertex_gaussian.size(); ++v) {
    sum += static_cast<double>(c.vertex_gaussian[v]) * c.vertex_area[v];
  }
  return sum;
}

TexturedMesh scaled(TexturedMesh m, float s) {
  for (float& p : m.positions) p *= s;
  return m;
}

// A level-3 icosphere with radius 1 + 0.25 sin(3x) cos(2y): curvature of both signs.
TexturedMesh bumpy_sphere() {
  TexturedMesh m = test::icosphere(3);
  for (int32_t v = 0; v < m.num_vertices(); ++v) {
    const Eigen::Vector3f p = m.position(v);
    const float r = 1.f + 0.25f * std::sin(3.f * p.x()) * std::cos(2.f * p.y());
    for (int a = 0; a < 3; ++a) m.positions[3 * v + a] = r * p[a];
  }
  return m;
}

TEST(Curvature, SphereOfRadiusTwo) {
  // Level 4: 2562 vertices, 12 of valence 5. Measured worst relative errors: H 1e-5, K 0.14 %.
  // Tolerance: 1 % at every vertex.
  const Curvature c = curvature_of(test::icosphere(4, 2.0));
  ASSERT_EQ(c.vertex_mean.size(), 2562u);
  for (size_t v = 0; v < c.vertex_mean.size(); ++v) {
    EXPECT_NEAR(c.vertex_mean[v], 0.5, 0.01 * 0.5) << "vertex " << v;
    EXPECT_NEAR(c.vertex_gaussian[v], 0.25, 0.01 * 0.25) << "vertex " << v;
  }
  double area = 0.0;
  for (float a : c.vertex_area) area += a;
  EXPECT_NEAR(area / (16.0 * kPi), 1.0, 2e-3);  // mixed areas tile the surface
}

TEST(Curvature, FlatGridIsZeroInsideAndClosesGaussBonnetOnTheBoundary) {
  const int n = 6;
  const Curvature c = curvature_of(test::plane_grid(n));
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) {
      const int v = j * (n + 1) + i;
      const bool interior = i > 0 && i < n && j > 0 && j < n;
      const bool corner = (i == 0 || i == n) && (j == 0 || j == n);
      if (interior) {
        EXPECT_NEAR(c.vertex_gaussian[v], 0.0, 1e-6) << i << "," << j;
        EXPECT_NEAR(c.vertex_mean[v], 0.0, 1e-6) << i << "," << j;
      }
      // Boundary defect pi - sum of angles: pi/2 at the corners, 0 along the sides.
      EXPECT_NEAR(c.vertex_gaussian[v] * c.vertex_area[v], corner ? kPi / 2 : 0.0, 1e-6)
          << i << "," << j;
    }
  }
  EXPECT_NEAR(total_defect(c), 2.0 * kPi, 1e-5);  // a disc: chi = 1
}

TEST(Curvature, ScalingByS) {
  // K scales by 1/s^2 and H by 1/s. Powers of two scale float positions exactly (tight bound);
  // s = 3 rounds the positions (looser bound).
  const TexturedMesh m = bumpy_sphere();
  const Curvature c = curvature_of(m);
  float kmin = 0.f, kmax = 0.f;
  for (float k : c.vertex_gaussian) {
    kmin = std::min(kmin, k);
    kmax = std::max(kmax, k);
  }
  ASSERT_LT(kmin, 0.f);  // the test shape has saddles
  for (const auto& [s, tol] : {std::pair<float, double>{8.f, 1e-5}, {0.125f, 1e-5}, {3.f, 1e-3}}) {
    const Curvature cs = curvature_of(scaled(m, s));
    for (size_t v = 0; v < c.vertex_gaussian.size(); ++v) {
      EXPECT_NEAR(cs.vertex_gaussian[v] * s * s, c.vertex_gaussian[v], tol * kmax) << s;
      EXPECT_NEAR(cs.vertex_mean[v] * s, c.vertex_mean[v], tol * 2.0) << s;
    }
    for (size_t f = 0; f < c.face_gaussian.size(); ++f) {
      EXPECT_NEAR(cs.face_gaussian[f] * s * s, c.face_gaussian[f], tol * kmax) << s;
      EXPECT_NEAR(cs.face_mean[f] * s, c.face_mean[f], tol * 2.0) << s;
    }
  }
}

TEST(Curvature, CubeCornersCarryAQuarterTurn) {
  const Curvature c = curvature_of(test::cube());
  ASSERT_EQ(c.vertex_gaussian.size(), 8u);
  for (int v = 0; v < 8; ++v) {
    EXPECT_NEAR(c.vertex_gaussian[v] * c.vertex_area[v], kPi / 2, 1e-6) << v;
    EXPECT_GT(c.vertex_mean[v], 0.f) << v;  // convex
  }
  double area = 0.0;
  for (float a : c.vertex_area) area += a;
  EXPECT_NEAR(area, 6.0, 1e-6);
}

TEST(Curvature, GaussBonnet) {
  for (int level = 0; level <= 4; ++level) {
    EXPECT_NEAR(total_defect(curvature_of(test::icosphere(level))) / (4.0 * kPi), 1.0, 1e-6)
        << "icosphere " << level;
  }
  EXPECT_NEAR(total_defect(curvature_of(test::cube())) / (4.0 * kPi), 1.0, 1e-6);
  EXPECT_NEAR(total_defect(curvature_of(test::tetrahedron())) / (4.0 * kPi), 1.0, 1e-6);
  EXPECT_NEAR(total_defect(curvature_of(bumpy_sphere())) / (4.0 * kPi), 1.0, 1e-6);
  // Torus: chi = 0; compare with the total absolute defect.
  const Curvature t = curvature_of(test::torus(24, 12));
  double abs_sum = 0.0;
  for (size_t v = 0; v < t.vertex_gaussian.size(); ++v) {
    abs_sum += std::abs(static_cast<double>(t.vertex_gaussian[v]) * t.vertex_area[v]);
  }
  EXPECT_NEAR(total_defect(t), 0.0, 1e-6 * abs_sum);
}

TEST(Curvature, TorusSignsAndValues) {
  // R = 3, r = 1: outer equator K = 1/4, H = 5/8; inner equator K = -1/2, H = 1/4. Measured
  // worst relative errors 0.3 % (K) and 0.45 % (H); tolerance 1 %.
  const int n = 96, m = 32;
  const Curvature c = curvature_of(test::torus(n, m, 3.0, 1.0));
  for (int i = 0; i < n; ++i) {
    const int outer = i * m, inner = i * m + m / 2;
    EXPECT_NEAR(c.vertex_gaussian[outer], 0.25, 0.01 * 0.25);
    EXPECT_NEAR(c.vertex_mean[outer], 0.625, 0.01 * 0.625);
    EXPECT_NEAR(c.vertex_gaussian[inner], -0.5, 0.01 * 0.5);
    EXPECT_NEAR(c.vertex_mean[inner], 0.25, 0.01 * 0.25);
  }
}

TEST(Curvature, FaceValuesAreMeansOfTheirVertices) {
  const TexturedMesh m = bumpy_sphere();
  const Topology t = build_topology(m);
  const Curvature c = compute_curvature(m, t);
  ASSERT_EQ(c.face_gaussian.size(), static_cast<size_t>(m.num_faces()));
  for (int32_t f = 0; f < m.num_faces(); ++f) {
    double g = 0.0, h = 0.0;
    for (int k = 0; k < 3; ++k) {
      g += c.vertex_gaussian[t.weld.faces[3 * f + k]] / 3.0;
      h += c.vertex_mean[t.weld.faces[3 * f + k]] / 3.0;
    }
    EXPECT_NEAR(c.face_gaussian[f], g, 1e-6 * (1.0 + std::abs(g)));
    EXPECT_NEAR(c.face_mean[f], h, 1e-6 * (1.0 + std::abs(h)));
  }
}

// Splits the sphere along the great circle x = 0 as an exporter splits a UV seam: faces with
// x > 0 get their own copies (appended) of the seam vertices, moved by `shift` along x.
TexturedMesh seam_split(const TexturedMesh& in, float shift, int* num_copies) {
  TexturedMesh m = in;
  const int32_t nv = in.num_vertices(), nf = in.num_faces();
  std::vector<char> east(nf), used_east(nv), used_west(nv);
  for (int32_t f = 0; f < nf; ++f) {
    float x = 0.f;
    for (int k = 0; k < 3; ++k) x += in.position(in.faces[3 * f + k]).x();
    east[f] = x > 0.f;
    for (int k = 0; k < 3; ++k) (east[f] ? used_east : used_west)[in.faces[3 * f + k]] = 1;
  }
  std::vector<int32_t> copy(nv, kNone);
  *num_copies = 0;
  for (int32_t v = 0; v < nv; ++v) {
    if (!used_east[v] || !used_west[v]) continue;
    copy[v] = m.num_vertices();
    const Eigen::Vector3f p = in.position(v);
    m.positions.insert(m.positions.end(), {p.x() + shift, p.y(), p.z()});
    ++*num_copies;
  }
  for (int32_t f = 0; f < nf; ++f) {
    if (!east[f]) continue;
    for (int k = 0; k < 3; ++k) {
      int32_t& v = m.faces[3 * f + k];
      if (copy[v] != kNone) v = copy[v];
    }
  }
  return m;
}

TEST(Curvature, SeamSplitSphereMatchesTheWeldedOne) {
  const TexturedMesh sphere = test::icosphere(3);
  const Curvature welded = curvature_of(sphere);
  int copies = 0;
  const TexturedMesh split = seam_split(sphere, 0.f, &copies);
  ASSERT_GT(copies, 30);
  const Topology t = build_topology(split);
  EXPECT_TRUE(t.is_closed_manifold());
  ASSERT_EQ(t.weld.num_welded, sphere.num_vertices());  // copies come last: ids unchanged
  const Curvature c = compute_curvature(split, t);
  EXPECT_EQ(c.vertex_gaussian, welded.vertex_gaussian);
  EXPECT_EQ(c.vertex_mean, welded.vertex_mean);
  EXPECT_EQ(c.face_gaussian, welded.face_gaussian);
  EXPECT_EQ(c.face_mean, welded.face_mean);

  // Copies moved beyond the weld tolerance stay apart: two open hemispheres, and the seam
  // vertices' curvature is far off (their angle defect is taken against pi).
  const TexturedMesh apart = seam_split(sphere, 1e-3f, &copies);
  const Topology ta = build_topology(apart);
  EXPECT_GT(ta.num_boundary_edges, 0);
  EXPECT_EQ(ta.num_components, 2);
  const Curvature ca = compute_curvature(apart, ta);
  float worst = 0.f;
  for (int32_t v = 0; v < sphere.num_vertices(); ++v) {
    worst = std::max(worst, std::abs(ca.vertex_gaussian[v] - welded.vertex_gaussian[v]));
  }
  EXPECT_GT(worst, 10.f);
}

TEST(Curvature, DegenerateFacesGiveFiniteValues) {
  TexturedMesh m = test::plane_grid(3);
  const int32_t nv = m.num_vertices();
  m.faces.insert(m.faces.end(), {0, 0, 1});                               // collapsed
  m.positions.insert(m.positions.end(), {10, 0, 0, 11, 0, 0, 12, 0, 0});  // collinear
  m.faces.insert(m.faces.end(), {nv, nv + 1, nv + 2});
  m.positions.insert(m.positions.end(), {10, 2, 0, 12, 2, 0, 11, 2.00001f, 0});  // near-sliver
  m.faces.insert(m.faces.end(), {nv + 3, nv + 4, nv + 5});
  m.positions.insert(m.positions.end(), {20, 20, 20});  // isolated vertex
  m.face_materials.clear();
  const Topology t = build_topology(m);
  const Curvature c = compute_curvature(m, t);
  for (const auto* a :
       {&c.vertex_gaussian, &c.vertex_mean, &c.vertex_area, &c.face_gaussian, &c.face_mean}) {
    for (float x : *a) ASSERT_TRUE(std::isfinite(x));
  }
  EXPECT_EQ(c.vertex_gaussian[nv + 6], 0.f);
  EXPECT_EQ(c.vertex_mean[nv + 6], 0.f);
  EXPECT_EQ(c.vertex_area[nv], 0.f);
  // The grid itself is unaffected by the collapsed face on its corner edge.
  const Curvature grid = curvature_of(test::plane_grid(3));
  for (int32_t v = 0; v < nv; ++v) EXPECT_EQ(c.vertex_gaussian[v], grid.vertex_gaussian[v]);
}

TEST(Curvature, FlatSliverClosesTheAngleSumAtATJunction) {
  // Rectangle A(0,0) B(2,0) C(2,1) D(0,1) with M(1,0) on AB; the zero-area face (A,B,M) makes M
  // interior. Its angles (0, 0, pi) complete M's angle sum to 2 pi: K(M) = 0, not pi / area.
  TexturedMesh m;
  m.positions = {0, 0, 0, 2, 0, 0, 2, 1, 0, 0, 1, 0, 1, 0, 0};
  m.faces = {0, 4, 3, 4, 2, 3, 4, 1, 2, 0, 1, 4};
  const Topology t = build_topology(m);
  EXPECT_EQ(t.edge_kinds[3 * 3 + 1], EdgeKind::kManifold);  // (B, M) now has two faces
  const Curvature c = compute_curvature(m, t);
  EXPECT_GT(c.vertex_area[4], 0.f);
  EXPECT_NEAR(c.vertex_gaussian[4], 0.0, 1e-6);
  EXPECT_NEAR(c.vertex_mean[4], 0.0, 1e-6);
}

}  // namespace
}  // namespace texsal
