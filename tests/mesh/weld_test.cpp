#include "texsal/mesh/weld.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <set>

#include "support/test_helpers.h"
#include "texsal/mesh/error.h"

namespace texsal {
namespace {

TexturedMesh point_cloud(const std::vector<Eigen::Vector3f>& points) {
  TexturedMesh m;
  for (const auto& p : points) m.positions.insert(m.positions.end(), {p.x(), p.y(), p.z()});
  m.source_path = "points";
  return m;
}

std::vector<int32_t> iota_vector(int32_t n) {
  std::vector<int32_t> v(n);
  std::iota(v.begin(), v.end(), 0);
  return v;
}

TEST(Weld, MeshWithoutDuplicatesKeepsItsNumbering) {
  for (const TexturedMesh& m : {test::tetrahedron(), test::cube(), test::icosphere(3)}) {
    const WeldResult w = weld_positions(m);
    EXPECT_EQ(w.num_welded, m.num_vertices()) << m.source_path;
    EXPECT_EQ(w.vertex_map, iota_vector(m.num_vertices())) << m.source_path;
    EXPECT_EQ(w.faces, m.faces) << m.source_path;
  }
}

TEST(Weld, SeamStripMergesTheDuplicatedDiagonal) {
  const WeldResult w = weld_positions(test::seam_strip());
  EXPECT_EQ(w.num_welded, 4);
  EXPECT_EQ(w.vertex_map, (std::vector<int32_t>{0, 1, 2, 0, 2, 3}));
  EXPECT_EQ(w.faces, (std::vector<int32_t>{0, 1, 2, 0, 2, 3}));
}

TEST(Weld, IdsFollowFirstOccurrence) {
  // Positions A B A C B D: ids 0 1 0 2 1 3.
  TexturedMesh m = point_cloud({{0, 0, 0}, {1, 0, 0}, {0, 0, 0}, {0, 1, 0}, {1, 0, 0}, {0, 0, 1}});
  m.faces = {2, 4, 3, 5, 0, 1};
  const WeldResult w = weld_positions(m);
  EXPECT_EQ(w.num_welded, 4);
  EXPECT_EQ(w.vertex_map, (std::vector<int32_t>{0, 1, 0, 2, 1, 3}));
  EXPECT_EQ(w.faces, (std::vector<int32_t>{0, 1, 2, 3, 0, 1}));
}

TEST(Weld, DefaultToleranceMergesOnlyNearExactDuplicates) {
  // Diagonal sqrt(2): the default tolerance is 1.41e-7. One float step at 0.5 is 5.96e-8 (merged),
  // three steps are 1.79e-7 (kept apart).
  const float one_up = std::nextafter(0.5f, 1.f);
  const float three_up = std::nextafter(std::nextafter(one_up, 1.f), 1.f);
  const TexturedMesh m =
      point_cloud({{0, 0, 0}, {1, 1, 0}, {0.5f, 0.5f, 0}, {one_up, 0.5f, 0}, {0.5f, three_up, 0}});
  const WeldResult w = weld_positions(m);
  EXPECT_EQ(w.vertex_map, (std::vector<int32_t>{0, 1, 2, 2, 3}));
}

TEST(Weld, ExplicitToleranceIsRelativeToTheDiagonal) {
  // Diagonal 2 (0,0,0)-(2,0,0); tolerance 1e-3 * 2 = 2e-3.
  const TexturedMesh m =
      point_cloud({{0, 0, 0}, {2, 0, 0}, {1, 0, 0}, {1, 1.9e-3f, 0}, {1, 0, 2.1e-3f}});
  WeldOptions opt;
  opt.relative_tolerance = 1e-3;
  EXPECT_EQ(weld_positions(m, opt).vertex_map, (std::vector<int32_t>{0, 1, 2, 2, 3}));
}

TEST(Weld, ZeroToleranceIsExactEquality) {
  const float one_up = std::nextafter(0.5f, 1.f);
  const TexturedMesh m = point_cloud({{0.f, 0.f, 0.f},
                                      {-0.f, 0.f, -0.f},
                                      {0.5f, 0.5f, 0.5f},
                                      {one_up, 0.5f, 0.5f},
                                      {0.5f, 0.5f, 0.5f}});
  WeldOptions exact;
  exact.relative_tolerance = 0.0;
  const WeldResult w = weld_positions(m, exact);
  EXPECT_EQ(w.vertex_map, (std::vector<int32_t>{0, 0, 1, 2, 1}));  // +0 == -0
  EXPECT_EQ(w.num_welded, 3);
}

TEST(Weld, DoesNotChainMergeALineOfClosePoints) {
  // Tolerance 1e-3 (diagonal 1), points spaced 0.9e-3 apart: each point is within the tolerance of
  // its neighbours but not of the one after, so clusters are pairs around their first point.
  std::vector<Eigen::Vector3f> pts = {{1, 0, 0}};  // sets the diagonal to 1
  for (int i = 0; i < 10; ++i) pts.emplace_back(0.9e-3f * static_cast<float>(i), 0.f, 0.f);
  WeldOptions opt;
  opt.relative_tolerance = 1e-3;
  const WeldResult w = weld_positions(point_cloud(pts), opt);
  EXPECT_EQ(w.vertex_map, (std::vector<int32_t>{0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5}));
  EXPECT_EQ(w.num_welded, 6);
}

TEST(Weld, JoinsTheClosestRepresentative) {
  // Tolerance 1e-2 (diagonal 1): representatives at x = 0.5 and x = 0.515 (too far to merge);
  // x = 0.508 and x = 0.507 are within reach of both and each joins the closer one.
  const TexturedMesh m = point_cloud(
      {{0, 0, 0}, {1, 0, 0}, {0.5f, 0, 0}, {0.515f, 0, 0}, {0.508f, 0, 0}, {0.507f, 0, 0}});
  WeldOptions opt;
  opt.relative_tolerance = 1e-2;
  EXPECT_EQ(weld_positions(m, opt).vertex_map, (std::vector<int32_t>{0, 1, 2, 3, 3, 2}));
}

// The same greedy rule, O(V^2): first representative in id order within the tolerance with the
// smallest distance.
std::vector<int32_t> brute_force_weld(const TexturedMesh& m, double relative_tolerance) {
  const auto [lo, hi] = bounding_box(m);
  const double tol = relative_tolerance * (hi - lo).norm();
  std::vector<int32_t> reps, map(m.num_vertices());
  for (int32_t v = 0; v < m.num_vertices(); ++v) {
    const Eigen::Vector3d p = m.position(v).cast<double>();
    int32_t best = kNone;
    double best_d2 = std::numeric_limits<double>::infinity();
    for (size_t w = 0; w < reps.size(); ++w) {
      const Eigen::Vector3d q = m.position(reps[w]).cast<double>();
      const double d2 = (p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                        (p[2] - q[2]) * (p[2] - q[2]);
      if (d2 <= tol * tol && d2 < best_d2) {
        best = static_cast<int32_t>(w);
        best_d2 = d2;
      }
    }
    if (best == kNone) {
      best = static_cast<int32_t>(reps.size());
      reps.push_back(v);
    }
    map[v] = best;
  }
  return map;
}

TEST(Weld, HashGridMatchesBruteForceOnJitteredDuplicates) {
  // 1e-3: cells sized by the vertex spacing; 1e-5: cells 16 tolerances wide; 0: exact, with
  // copies one float step apart that must stay apart.
  for (const double rel : {1e-3, 1e-5, 0.0}) {
    SCOPED_TRACE(rel);
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> unit(0.f, 1.f);
    std::normal_distribution<float> gauss(0.f, 1.f);
    const float tol = static_cast<float>(rel * std::sqrt(3.0));  // the diagonal is sqrt(3)
    std::vector<Eigen::Vector3f> pts = {{0.f, 0.f, 0.f}, {1.f, 1.f, 1.f}};
    for (int i = 0; i < 1500; ++i) pts.emplace_back(unit(rng), unit(rng), unit(rng));
    // Copies jittered to 0..2 tolerances, many of them straddling grid cells; a quarter exact.
    for (int i = 0; i < 3000; ++i) {
      const Eigen::Vector3f& base = pts[2 + i % 1500];
      if (i % 4 == 0) {
        pts.push_back(base);
      } else if (rel == 0.0) {
        pts.emplace_back(std::nextafter(base.x(), 2.f), base.y(), base.z());
      } else {
        const Eigen::Vector3f dir =
            Eigen::Vector3f(gauss(rng), gauss(rng), gauss(rng)).normalized();
        pts.push_back(base + 2.f * tol * unit(rng) * dir);
      }
    }
    std::shuffle(pts.begin() + 1502, pts.end(), rng);
    const TexturedMesh m = point_cloud(pts);
    WeldOptions opt;
    opt.relative_tolerance = rel;
    const WeldResult w = weld_positions(m, opt);
    EXPECT_EQ(w.vertex_map, brute_force_weld(m, rel));
    const int32_t merged = m.num_vertices() - w.num_welded;
    EXPECT_GE(merged, 750);   // at least the exact copies ...
    EXPECT_LT(merged, 3000);  // ... while copies beyond the tolerance stay apart
    if (rel == 0.0) {
      std::set<std::array<float, 3>> distinct;
      for (const auto& p : pts) distinct.insert({p.x(), p.y(), p.z()});
      EXPECT_EQ(w.num_welded, static_cast<int32_t>(distinct.size()));
    }
  }
}

TEST(Weld, UnreferencedVerticesGetIds) {
  TexturedMesh m = point_cloud({{0, 0, 0}, {9, 9, 9}, {1, 0, 0}, {0, 1, 0}, {9, 9, 9}});
  m.faces = {0, 2, 3};
  const WeldResult w = weld_positions(m);
  EXPECT_EQ(w.vertex_map, (std::vector<int32_t>{0, 1, 2, 3, 1}));
  EXPECT_EQ(w.faces, (std::vector<int32_t>{0, 2, 3}));
}

TEST(Weld, SinglePointAndEmptyMesh) {
  const WeldResult one = weld_positions(point_cloud({{3, 3, 3}, {3, 3, 3}}));
  EXPECT_EQ(one.vertex_map, (std::vector<int32_t>{0, 0}));
  const WeldResult none = weld_positions(TexturedMesh{});
  EXPECT_EQ(none.num_welded, 0);
  EXPECT_TRUE(none.faces.empty());
}

TEST(Weld, RejectsNonFinitePositionsAndBadIndices) {
  TexturedMesh nan = test::tetrahedron();
  nan.positions[4] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(weld_positions(nan), InvalidInputError);
  TexturedMesh bad = test::tetrahedron();
  bad.faces[5] = 4;
  try {
    weld_positions(bad);
    FAIL() << "expected InvalidInputError";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("face 1"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace texsal
