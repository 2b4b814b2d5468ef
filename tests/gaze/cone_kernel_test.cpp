// The cone kernel: Gaussian weights, front-facing and occlusion rules, the accelerated query equal
// to a loop over all faces, and the rays variant.
#include "texsal/gaze/cone_kernel.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>

#include "support/test_helpers.h"
#include "texsal/mesh/geometry.h"

namespace texsal {
namespace {

constexpr double kPi = 3.14159265358979323846;

// n x n grid of quads (2 triangles each) covering [-h, h]^2 in the plane z, normals +z.
void add_grid(TexturedMesh& m, int n, float h, float z) {
  const int32_t base = m.num_vertices();
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i)
      m.positions.insert(m.positions.end(), {-h + 2 * h * i / n, -h + 2 * h * j / n, z});
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int32_t a = base + j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      m.faces.insert(m.faces.end(), {a, b, d, a, d, c});
    }
  m.face_materials.assign(m.faces.size() / 3, kNone);
}

// A mesh with its Embree scene and face geometry.
struct SceneRig {
  TexturedMesh mesh;
  RaycastDevice device;
  std::unique_ptr<RaycastScene> scene;
  FaceGeometry geo;
  explicit SceneRig(TexturedMesh m) : mesh(std::move(m)) {
    scene = std::make_unique<RaycastScene>(device, mesh);
    geo = compute_face_geometry(mesh.positions, mesh.faces);
  }
};

struct KernelRig : SceneRig {
  std::unique_ptr<ConeKernel> kernel;
  explicit KernelRig(TexturedMesh m, const ConeKernelOptions& opt = {}) : SceneRig(std::move(m)) {
    kernel = std::make_unique<ConeKernel>(*scene, geo.centers, geo.normals, opt);
  }
  Eigen::Vector3f center(int32_t f) const {
    return {geo.centers[3 * f], geo.centers[3 * f + 1], geo.centers[3 * f + 2]};
  }
  std::vector<double> run(const Eigen::Vector3f& eye, const Eigen::Vector3f& dir, double dt = 1.0) {
    std::vector<double> out(mesh.num_faces(), 0.0);
    ConeScratch s;
    kernel->accumulate(eye, dir, dt, out.data(), s);
    return out;
  }
};

TEST(ConeKernel, OccludedFacesGetNoWeight) {
  TexturedMesh m;
  add_grid(m, 40, 1.f, 0.f);  // back wall: faces 0..3199
  const int32_t wall_faces = m.num_faces();
  add_grid(m, 2, 0.1f, 0.5f);  // occluder in front of its centre
  const Eigen::Vector3f eye(0, 0, 5), dir(0, 0, -1);
  KernelRig with(m);
  const std::vector<double> w = with.run(eye, dir, 0.5);
  ConeKernelOptions no_occ;
  no_occ.occlusion = false;
  KernelRig without(m, no_occ);
  const std::vector<double> w_all = without.run(eye, dir, 0.5);
  // The occluder's shadow on the wall is |x|, |y| < 0.1 * 5 / 4.5 = 0.111.
  int shadowed = 0, lit = 0;
  for (int32_t f = 0; f < wall_faces; ++f) {
    const Eigen::Vector3f c = with.center(f);
    const float r = std::max(std::abs(c.x()), std::abs(c.y()));
    if (r < 0.10f) {
      ++shadowed;
      EXPECT_EQ(w[f], 0.0) << f;
      EXPECT_GT(w_all[f], 0.0) << f;  // would be seen without the occluder
    } else if (r > 0.125f && c.norm() < 0.2f) {
      ++lit;
      EXPECT_GT(w[f], 0.0) << f;
      EXPECT_DOUBLE_EQ(w[f], w_all[f]) << f;
    }
  }
  EXPECT_GT(shadowed, 20);
  EXPECT_GT(lit, 20);
  for (int32_t f = wall_faces; f < m.num_faces(); ++f) EXPECT_GT(w[f], 0.0) << "occluder " << f;
  // Weight is dt * exp(-theta^2 / 2 sigma^2) at the face centre.
  const int32_t f = wall_faces;  // first occluder face
  const Eigen::Vector3d to_c = (with.center(f) - eye).cast<double>();
  const double th = std::atan2(to_c.cross(dir.cast<double>()).norm(), to_c.dot(dir.cast<double>()));
  const double sigma = kPi / 180.0;
  EXPECT_NEAR(w[f], 0.5 * std::exp(-th * th / (2 * sigma * sigma)), 1e-5);
}

TEST(ConeKernel, BackFacingFacesAndFacesOutsideTheConeGetNoWeight) {
  TexturedMesh m;
  add_grid(m, 40, 1.f, 0.f);
  KernelRig s(m);
  const std::vector<double> behind = s.run({0, 0, -5}, {0, 0, 1});
  for (double x : behind) EXPECT_EQ(x, 0.0);
  const std::vector<double> front = s.run({0, 0, 5}, {0, 0, -1});
  const double cut = std::tan(3.0 * kPi / 180.0) * 5.0;  // cone radius on the wall
  for (int32_t f = 0; f < m.num_faces(); ++f) {
    const Eigen::Vector3f c = s.center(f);
    const double r = std::hypot(c.x(), c.y());
    if (r > cut * 1.001) {
      EXPECT_EQ(front[f], 0.0) << f;
    }
    if (r < cut * 0.999) {
      EXPECT_GT(front[f], 0.0) << f;
    }
  }
}

TEST(ConeKernel, AcceleratedQueryEqualsALoopOverAllFaces) {
  const TexturedMesh m = test::icosphere(4);  // 5120 faces
  ConeKernelOptions opt;
  opt.sigma_deg = 2.0;
  KernelRig s(m, opt);
  std::mt19937 rng(3);
  std::normal_distribution<float> g(0.f, 1.f);
  const float cut = static_cast<float>(3 * opt.sigma_deg * kPi / 180.0);
  const float sigma = static_cast<float>(opt.sigma_deg * kPi / 180.0);
  int64_t total_touched = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector3f eye = Eigen::Vector3f(g(rng), g(rng), g(rng)).normalized() * 3.f;
    const Eigen::Vector3f aim = Eigen::Vector3f(g(rng), g(rng), g(rng)) * 0.4f;
    const Eigen::Vector3f dir = (aim - eye).normalized();
    const std::vector<double> fast = s.run(eye, dir);
    for (int32_t f = 0; f < m.num_faces(); ++f) {
      const Eigen::Vector3f c = s.center(f);
      const Eigen::Vector3f n(s.geo.normals[3 * f], s.geo.normals[3 * f + 1],
                              s.geo.normals[3 * f + 2]);
      double expect = 0.0;
      const Eigen::Vector3d to_c = (c - eye).cast<double>(), dd = dir.cast<double>();
      const double th = std::atan2(to_c.cross(dd).norm(), to_c.dot(dd));
      if (th <= cut && n.dot(c - eye) < 0.f) {
        Ray r;
        r.origin = eye;
        r.dir = c - eye;
        r.tfar = 1.f - 1e-4f;
        if (!s.scene->occluded(r)) expect = std::exp(-th * th / (2.0 * sigma * sigma));
      }
      ASSERT_NEAR(fast[f], expect, 2e-5) << "trial " << trial << " face " << f;
      total_touched += expect > 0;
    }
  }
  EXPECT_GT(total_touched, 200);
}

TEST(ConeKernel, FrontQueryEqualsABruteForceLoopAndCullsBackFacingSubtrees) {
  // A wavy sphere (both convex and concave parts) and random cones from outside and inside it:
  // query_front must return exactly the front-facing centres inside the cone, using the same
  // float tests as a plain loop, and query_cone all centres inside the cone.
  TexturedMesh m = test::icosphere(4);
  for (int32_t v = 0; v < m.num_vertices(); ++v) {
    Eigen::Map<Eigen::Vector3f> p(m.positions.data() + 3 * v);
    p *= 1.f + 0.15f * std::sin(5.f * p.x()) * std::cos(4.f * p.y());
  }
  const FaceGeometry geo = compute_face_geometry(m.positions, m.faces);
  const CentreTree tree(geo.centers, geo.normals);
  std::mt19937 rng(11);
  std::normal_distribution<float> g(0.f, 1.f);
  int64_t total = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const float dist = trial % 3 == 0 ? 0.3f : 3.f;
    const Eigen::Vector3f eye = Eigen::Vector3f(g(rng), g(rng), g(rng)).normalized() * dist;
    const Eigen::Vector3f dir = (Eigen::Vector3f(g(rng), g(rng), g(rng)) * 0.4f - eye).normalized();
    const float half = static_cast<float>((trial % 2 ? 3.0 : 20.0) * kPi / 180.0);
    const float cos2 = std::cos(half) * std::cos(half);
    std::vector<int32_t> front, cone, expect_front, expect_cone;
    tree.query_front(eye, dir, half, [&](int32_t k, int32_t f) {
      EXPECT_EQ(tree.index(k), f);
      front.push_back(f);
    });
    tree.query_cone(eye, dir, half, [&](int32_t f) { cone.push_back(f); });
    for (int32_t f = 0; f < m.num_faces(); ++f) {
      const Eigen::Vector3f q =
          Eigen::Vector3f(geo.centers[3 * f], geo.centers[3 * f + 1], geo.centers[3 * f + 2]) - eye;
      const Eigen::Vector3f n(geo.normals[3 * f], geo.normals[3 * f + 1], geo.normals[3 * f + 2]);
      const float qd = q.dot(dir);
      if (!(qd > 0.f && qd * qd >= cos2 * q.squaredNorm())) continue;
      expect_cone.push_back(f);
      if (n.dot(q) < 0.f) expect_front.push_back(f);
    }
    std::sort(front.begin(), front.end());
    std::sort(cone.begin(), cone.end());
    ASSERT_EQ(front, expect_front) << "trial " << trial;
    ASSERT_EQ(cone, expect_cone) << "trial " << trial;
    total += static_cast<int64_t>(front.size());
  }
  EXPECT_GT(total, 1000);
}

// A sphere behind a small occluder whose shadow sweeps across the cone as the eye walks: 60
// samples of one fixation, 4 mm apart (0.0114 units at 0.35 m per unit), as at 120 Hz.
struct SweepRig : SceneRig {
  std::vector<KernelSample> samples;
  static TexturedMesh sphere_and_occluder() {
    TexturedMesh m = test::icosphere(4);
    add_grid(m, 4, 0.05f, 1.6f);  // its shadow is narrower than the cone
    return m;
  }
  SweepRig() : SceneRig(sphere_and_occluder()) {
    for (int i = 0; i < 60; ++i) {
      KernelSample s;
      s.eye = Eigen::Vector3f(-0.35f + 0.0114f * i, 0.05f, 4.0f);
      s.dir = (Eigen::Vector3f(0, 0, 1) - s.eye).normalized();
      s.dt = 1.0 / 120;
      s.id = static_cast<uint64_t>(i);
      samples.push_back(s);
    }
  }
  // The map of the fixation with `reuse_m`, and the rays it cast.
  std::vector<double> run(double reuse_m, bool occlusion, int64_t* rays = nullptr) const {
    ConeKernelOptions opt;
    opt.visibility_reuse_m = reuse_m;
    opt.occlusion = occlusion;
    const ConeKernel kernel(*scene, geo.centers, geo.normals, opt, 0.35);
    std::vector<double> out(mesh.num_faces(), 0.0);
    ConeScratch s;
    kernel.accumulate_fixation(samples.data(), static_cast<int64_t>(samples.size()), out.data(), s);
    if (rays) *rays = s.rays_cast;
    return out;
  }
};

TEST(ConeKernel, VisibilityReuseOnAStraightWalkEqualsExactAndCastsFewerRays) {
  const SweepRig rig;
  // Exact: every sample tests every candidate, as accumulate() one sample at a time does.
  int64_t exact_rays = 0, reuse_rays = 0;
  const std::vector<double> exact = rig.run(0.0, true, &exact_rays);
  {
    ConeKernelOptions opt;
    const ConeKernel kernel(*rig.scene, rig.geo.centers, rig.geo.normals, opt, 0.35);
    std::vector<double> one(rig.mesh.num_faces(), 0.0);
    ConeScratch s;
    for (const KernelSample& k : rig.samples) kernel.accumulate(k.eye, k.dir, k.dt, one.data(), s);
    EXPECT_EQ(one, exact);
    EXPECT_EQ(s.rays_cast, exact_rays);
  }
  // The shadow edge crosses face centres inside brackets (faces lit for part of the walk).
  const std::vector<double> unoccluded = rig.run(0.0, false);
  int partly = 0;
  for (int32_t f = 0; f < rig.mesh.num_faces(); ++f)
    partly += exact[f] > 0 && exact[f] < unoccluded[f] * (1 - 1e-6);
  EXPECT_GT(partly, 8);  // 14
  // Along a straight walk a centre changes visibility at most once, so testing the bracket ends
  // (3 cm apart: 8 samples) and the samples between ends that disagree gives the exact map.
  const std::vector<double> reuse = rig.run(0.03, true, &reuse_rays);
  EXPECT_EQ(reuse, exact);
  EXPECT_LT(reuse_rays * 4, exact_rays);
  // A longer reach casts fewer rays still, and the map stays exact.
  int64_t long_rays = 0;
  EXPECT_EQ(rig.run(0.1, true, &long_rays), exact);
  EXPECT_LT(long_rays, reuse_rays);
}

TEST(ConeKernel, RaysKernelSpreadsTheSampleWeightOverHitFaces) {
  TexturedMesh m;
  add_grid(m, 40, 1.f, 0.f);
  ConeKernelOptions opt;
  opt.type = KernelType::kRays;
  opt.rays_per_sample = 4000;
  KernelRig rays(m, opt);
  const std::vector<double> w = rays.run({0, 0, 5}, {0, 0, -1}, 0.25);
  double sum = 0;
  for (double x : w) sum += x;
  EXPECT_NEAR(sum, 0.25, 1e-9);  // every ray of the cone hits the wall
  KernelRig cone(m);
  const std::vector<double> c = cone.run({0, 0, 5}, {0, 0, -1}, 0.25);
  // Same Gaussian: the two maps correlate strongly.
  double ma = 0, mb = 0;
  for (size_t f = 0; f < w.size(); ++f) {
    ma += w[f];
    mb += c[f];
  }
  ma /= w.size();
  mb /= w.size();
  double sab = 0, saa = 0, sbb = 0;
  for (size_t f = 0; f < w.size(); ++f) {
    sab += (w[f] - ma) * (c[f] - mb);
    saa += (w[f] - ma) * (w[f] - ma);
    sbb += (c[f] - mb) * (c[f] - mb);
  }
  EXPECT_GT(sab / std::sqrt(saa * sbb), 0.9);
}

}  // namespace
}  // namespace texsal
