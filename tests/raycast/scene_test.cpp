// Embree scene: hit fields against hand-computed values, batches against a brute-force
// Moller-Trumbore loop, occlusion, move semantics.
#include "texsal/raycast/scene.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "support/test_helpers.h"

namespace texsal {
namespace {

// Brute force closest hit: returns (face, t) or (-1, inf).
std::pair<int32_t, float> brute_force(const TexturedMesh& m, const Ray& r) {
  int32_t best = kNone;
  float best_t = std::numeric_limits<float>::infinity();
  for (int32_t f = 0; f < m.num_faces(); ++f) {
    const Eigen::Vector3f p0 = m.position(m.face_vertex(f, 0)),
                          p1 = m.position(m.face_vertex(f, 1)),
                          p2 = m.position(m.face_vertex(f, 2));
    const Eigen::Vector3f e1 = p1 - p0, e2 = p2 - p0, pv = r.dir.cross(e2);
    const float det = e1.dot(pv);
    if (std::abs(det) < 1e-12f) continue;
    const Eigen::Vector3f tv = r.origin - p0;
    const float u = tv.dot(pv) / det;
    if (u < 0 || u > 1) continue;
    const Eigen::Vector3f qv = tv.cross(e1);
    const float v = r.dir.dot(qv) / det;
    if (v < 0 || u + v > 1) continue;
    const float t = e2.dot(qv) / det;
    if (t > r.tnear && t < best_t) {
      best_t = t;
      best = f;
    }
  }
  return {best, best_t};
}

TexturedMesh one_triangle() {
  TexturedMesh m;
  m.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  m.faces = {0, 1, 2};
  m.uvs = {0.f, 0.f, 1.f, 0.f, 0.f, 1.f};
  m.face_uvs = {0, 1, 2};
  m.face_materials = {kNone};
  return m;
}

TEST(RaycastScene, HitReportsFaceBarycentricsDistanceUvAndSide) {
  RaycastDevice device;
  TexturedMesh m = one_triangle();
  m.uvs = {0.5f, 0.5f, 1.f, 0.5f, 0.5f, 1.f};  // uv = (0.5, 0.5) + 0.5 * (u, v)
  const RaycastScene scene(device, m);
  Ray r;
  r.origin = {0.2f, 0.3f, 2.f};
  r.dir = {0.f, 0.f, -2.f};  // not unit: t is in units of |dir|
  const Hit h = scene.intersect(r);
  ASSERT_EQ(h.face, 0);
  EXPECT_NEAR(h.u, 0.2f, 1e-6f);
  EXPECT_NEAR(h.v, 0.3f, 1e-6f);
  EXPECT_NEAR(h.t, 1.0f, 1e-6f);
  EXPECT_NEAR(h.uv.x(), 0.6f, 1e-6f);
  EXPECT_NEAR(h.uv.y(), 0.65f, 1e-6f);
  EXPECT_TRUE(h.front);  // counter-clockwise seen from +z
  r.origin.z() = -2.f;
  r.dir = {0.f, 0.f, 1.f};
  const Hit back = scene.intersect(r);
  ASSERT_EQ(back.face, 0);
  EXPECT_FALSE(back.front);
  r.origin = {0.8f, 0.8f, 2.f};  // outside the triangle (u + v > 1)
  r.dir = {0.f, 0.f, -1.f};
  EXPECT_EQ(scene.intersect(r).face, kNone);
}

TEST(RaycastScene, BatchedHitsMatchBruteForceOnTwoThreads) {
  const TexturedMesh m = test::icosphere(3);
  RaycastDevice device("threads=2");
  const RaycastScene scene(device, m);
  std::mt19937 rng(7);
  std::normal_distribution<float> g(0.f, 1.f);
  std::vector<Ray> rays(3000);
  for (Ray& r : rays) {
    r.origin = Eigen::Vector3f(g(rng), g(rng), g(rng)).normalized() * 3.f;
    const Eigen::Vector3f target = Eigen::Vector3f(g(rng), g(rng), g(rng)) * 0.6f;
    r.dir = (target - r.origin).normalized();
  }
  RaycastOptions opt;
  opt.threads = 2;
  opt.grain = 256;
  const std::vector<Hit> hits = scene.intersect(rays, opt);
  ASSERT_EQ(hits.size(), rays.size());
  int64_t n_hit = 0, mismatches = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    const auto [face, t] = brute_force(m, rays[i]);
    if (face != kNone) ++n_hit;
    if (face == kNone) {
      mismatches += hits[i].face != kNone;
      continue;
    }
    // On a shared edge either face is right; the distance must agree.
    if (hits[i].face == kNone || std::abs(hits[i].t - t) > 1e-4f) ++mismatches;
    if (hits[i].face != kNone) {
      EXPECT_TRUE(hits[i].front) << i;  // rays from outside hit fronts
    }
  }
  EXPECT_EQ(mismatches, 0);
  EXPECT_GT(n_hit, 2000);  // most rays aim inside the unit sphere
}

TEST(RaycastScene, OcclusionRespectsTheInterval) {
  RaycastDevice device;
  const RaycastScene scene(device, test::icosphere(2));
  Ray r;
  r.origin = {0.f, 0.f, 3.f};
  r.dir = {0.f, 0.f, -1.f};
  r.tfar = 1.5f;  // stops before the sphere at t ~ 2
  EXPECT_FALSE(scene.occluded(r));
  r.tfar = 2.5f;
  EXPECT_TRUE(scene.occluded(r));
  // Packets agree with single queries, including a partial last packet.
  std::vector<Ray> rays;
  for (int i = 0; i < 37; ++i) {
    Ray q = r;
    q.tfar = i % 2 ? 1.5f : 2.5f;
    q.origin.x() = 0.01f * i;
    rays.push_back(q);
  }
  const std::vector<uint8_t> occ = scene.occluded(rays);
  for (int i = 0; i < 37; ++i) EXPECT_EQ(occ[i], i % 2 ? 0 : 1) << i;
}

TEST(RaycastScene, OcclusionPacketsOfEveryWidthAgreeWithSingleRays) {
  // occluded_packets sends each tail to a packet of 1, 4, 8 or 16 lanes: every count up to 40
  // must give the single-ray answers, on both flags.
  RaycastDevice device;
  const RaycastScene scene(device, test::icosphere(3));
  std::mt19937 rng(7);
  std::normal_distribution<float> g(0.f, 1.f);
  std::vector<Ray> rays(40);
  for (Ray& r : rays) {
    r.origin = Eigen::Vector3f(g(rng), g(rng), g(rng)).normalized() * 3.f;
    r.dir = Eigen::Vector3f(g(rng), g(rng), g(rng)) * 0.5f - r.origin;
    r.tfar = std::uniform_real_distribution<float>(0.3f, 1.f)(rng);
  }
  int occluded = 0;
  for (int n = 1; n <= 40; ++n) {
    for (const bool coherent : {false, true}) {
      std::vector<uint8_t> out(n, 7);
      scene.occluded_packets(rays.data(), n, out.data(), coherent);
      for (int i = 0; i < n; ++i) {
        ASSERT_EQ(out[i], scene.occluded(rays[i]) ? 1 : 0) << "n " << n << " ray " << i;
        occluded += n == 40 && out[i];
      }
    }
  }
  EXPECT_GT(occluded, 5);  // both answers occur
  EXPECT_LT(occluded, 2 * 35);
}

TEST(RaycastScene, MovedSceneStillAnswers) {
  RaycastDevice device;
  RaycastScene a(device, one_triangle());
  RaycastScene b(std::move(a));
  RaycastDevice moved_device(std::move(device));
  EXPECT_EQ(a.get(), nullptr);
  EXPECT_EQ(b.num_faces(), 1);
  Ray r;
  r.origin = {0.1f, 0.1f, 1.f};
  r.dir = {0.f, 0.f, -1.f};
  EXPECT_EQ(b.intersect(r).face, 0);
  EXPECT_NEAR(b.intersect(r).t, 1.f, 1e-6f);
}

TEST(RaycastScene, RejectsOutOfRangeIndices) {
  RaycastDevice device;
  TexturedMesh m = one_triangle();
  m.faces[2] = 7;
  try {
    RaycastScene scene(device, m.positions, m.faces);
    FAIL() << "expected an error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("face 0 references vertex 7"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace texsal
