#include "texsal/geometry/point_ops.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "support/test_helpers.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/geometry.h"
#include "texsal/mesh/mesh_io.h"

namespace texsal::geometry {
namespace {

using Cloud = std::vector<float>;

PointsView view(const Cloud& c) {
  return {c.data(), static_cast<int64_t>(c.size() / 3)};
}

Cloud random_cloud(int64_t n, unsigned seed, float lo = 0.f, float hi = 1.f) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(lo, hi);
  Cloud c(3 * n);
  for (float& v : c) v = u(rng);
  return c;
}

/// An nx x ny x nz grid with unit spacing (integer coordinates, so every distance is exact and
/// many tie), its points in a seeded random order so that index order is not spatial order.
Cloud shuffled_grid(int nx, int ny, int nz, unsigned seed) {
  std::vector<std::array<float, 3>> p;
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      for (int k = 0; k < nz; ++k) p.push_back({float(i), float(j), float(k)});
  std::shuffle(p.begin(), p.end(), std::mt19937(seed));
  Cloud c;
  for (const auto& q : p) c.insert(c.end(), q.begin(), q.end());
  return c;
}

Cloud gather(const Cloud& c, const std::vector<int64_t>& idx) {
  Cloud out;
  for (int64_t i : idx) out.insert(out.end(), c.begin() + 3 * i, c.begin() + 3 * i + 3);
  return out;
}

// ---- brute-force references (the contracts of point_ops.h, written the obvious way) ----

float sq(const float* a, const float* b) {
  const float dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return dx * dx + dy * dy + dz * dz;
}

std::vector<int64_t> brute_fps(const Cloud& c, int64_t count, int64_t start) {
  const int64_t n = c.size() / 3;
  std::vector<float> md(n, std::numeric_limits<float>::infinity());
  std::vector<int64_t> out{start};
  while (static_cast<int64_t>(out.size()) < count) {
    const float* last = &c[3 * out.back()];
    int64_t best = 0;
    float best_d = -1.f;
    for (int64_t i = 0; i < n; ++i) {
      md[i] = std::min(md[i], sq(&c[3 * i], last));
      if (md[i] > best_d) best_d = md[i], best = i;
    }
    out.push_back(best);
  }
  return out;
}

// The PointNet++ CUDA kernel's loop: scan in index order, the first hit fills every slot.
std::vector<int64_t> brute_ball(const Cloud& c, const Cloud& q, float r, int64_t ns) {
  const int64_t n = c.size() / 3, m = q.size() / 3;
  std::vector<int64_t> out(m * ns, 0);
  for (int64_t j = 0; j < m; ++j) {
    int64_t cnt = 0;
    for (int64_t i = 0; i < n && cnt < ns; ++i) {
      if (sq(&c[3 * i], &q[3 * j]) > r * r) continue;
      if (cnt == 0) std::fill(out.begin() + j * ns, out.begin() + (j + 1) * ns, i);
      out[j * ns + cnt++] = i;
    }
  }
  return out;
}

std::vector<int64_t> brute_knn(const Cloud& c, const Cloud& q, int64_t k, std::vector<float>* d) {
  const int64_t n = c.size() / 3, m = q.size() / 3;
  std::vector<int64_t> out;
  if (d) d->clear();
  std::vector<std::pair<float, int64_t>> all(n);
  for (int64_t j = 0; j < m; ++j) {
    for (int64_t i = 0; i < n; ++i) all[i] = {sq(&c[3 * i], &q[3 * j]), i};
    std::partial_sort(all.begin(), all.begin() + k, all.end());
    for (int64_t t = 0; t < k; ++t) {
      out.push_back(all[t].second);
      if (d) d->push_back(all[t].first);
    }
  }
  return out;
}

// ---- farthest-point sampling ----

TEST(FarthestPointSampling, MatchesBruteForceOnRandomClouds) {
  for (unsigned seed : {1u, 2u, 3u}) {
    const Cloud c = random_cloud(4000 + 1000 * seed, seed, -1.f, 1.f);
    for (int64_t count : {1, 2, 37, 512}) {
      const auto got = farthest_point_sampling(view(c), count);
      ASSERT_EQ(got, brute_fps(c, count, 0)) << "seed " << seed << " count " << count;
      EXPECT_EQ(got[0], 0);
      EXPECT_EQ(std::set<int64_t>(got.begin(), got.end()).size(), got.size());
    }
    EXPECT_EQ(farthest_point_sampling(view(c), 100, 1234), brute_fps(c, 100, 1234));
  }
}

TEST(FarthestPointSampling, TiesGoToTheLowestIndex) {
  // From the origin, 1, 2 and 3 are all at distance 1: 1 wins; then 2 (distance 1 to the set, as
  // 3) wins over 3; 4 is a copy of 0 and never chosen until only distance 0 remains.
  const Cloud c = {0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, 0, 0};
  EXPECT_EQ(farthest_point_sampling(view(c), 4), (std::vector<int64_t>{0, 1, 2, 3}));
  // Everything chosen but the copy of 0: every distance is 0 and index 0 wins again.
  EXPECT_EQ(farthest_point_sampling(view(c), 5), (std::vector<int64_t>{0, 1, 2, 3, 0}));
  // A shuffled integer grid ties at nearly every step.
  const Cloud g = shuffled_grid(9, 8, 7, 5);
  for (int64_t start : {0, 17, 503}) {
    EXPECT_EQ(farthest_point_sampling(view(g), 200, start), brute_fps(g, 200, start));
  }
  // All points equal: every step finds distance 0 everywhere.
  const Cloud same(3 * 10, 0.5f);
  EXPECT_EQ(farthest_point_sampling(view(same), 3, 4), (std::vector<int64_t>{4, 0, 0}));
}

TEST(FarthestPointSampling, RejectsBadArguments) {
  const Cloud c = random_cloud(10, 1);
  EXPECT_THROW(farthest_point_sampling(view(c), 11), InvalidInputError);
  EXPECT_THROW(farthest_point_sampling(view(c), 0), InvalidInputError);
  EXPECT_THROW(farthest_point_sampling(view(c), 3, 10), InvalidInputError);
  EXPECT_THROW(farthest_point_sampling(view(c), 3, -1), InvalidInputError);
  EXPECT_THROW(farthest_point_sampling({nullptr, 5}, 1), InvalidInputError);
  EXPECT_THROW(farthest_point_sampling({c.data(), -1}, 1), InvalidInputError);
  Cloud bad = c;
  bad[7] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(farthest_point_sampling(view(bad), 3), InvalidInputError);
  try {
    farthest_point_sampling(view(c), 11);
    ADD_FAILURE() << "no throw";
  } catch (const InvalidInputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("11"), std::string::npos) << what;
    EXPECT_NE(what.find("10"), std::string::npos) << what;
  }
}

// ---- ball query ----

TEST(BallQuery, MatchesBruteForceOnRandomClouds) {
  const Cloud c = random_cloud(3000, 7);
  const Cloud centres = gather(c, farthest_point_sampling(view(c), 300));
  const Cloud off = random_cloud(2500, 8, -0.2f, 1.2f);  // not points of the cloud; >= 2048
  for (float r : {0.03f, 0.1f, 0.3f}) {
    for (int64_t ns : {1, 8, 32, 100}) {
      EXPECT_EQ(ball_query(view(c), view(centres), r, ns), brute_ball(c, centres, r, ns))
          << "r " << r << " ns " << ns;
      EXPECT_EQ(ball_query(view(c), view(off), r, ns), brute_ball(c, off, r, ns))
          << "r " << r << " ns " << ns;
    }
  }
}

TEST(BallQuery, IndexOrderPaddingAndTheCentre) {
  const Cloud c = random_cloud(2000, 9);
  const int64_t ns = 16;
  const float r = 0.15f;
  const auto idx = ball_query(view(c), view(c), r, ns);  // every point queries itself
  int64_t full = 0, padded = 0;
  for (int64_t q = 0; q < 2000; ++q) {
    const int64_t* row = &idx[q * ns];
    int64_t hits = 1;
    while (hits < ns && row[hits] != row[0]) ++hits;  // padding repeats the first hit
    for (int64_t j = 1; j < hits; ++j) ASSERT_LT(row[j - 1], row[j]) << "query " << q;
    for (int64_t j = hits; j < ns; ++j) ASSERT_EQ(row[j], row[0]) << "query " << q;
    for (int64_t j = 0; j < ns; ++j) ASSERT_LE(sq(&c[3 * row[j]], &c[3 * q]), r * r);
    // The centre is a hit: it is in the row, or the row is full of lower indices.
    const bool has_self = std::find(row, row + hits, q) != row + hits;
    EXPECT_TRUE(has_self || (hits == ns && row[ns - 1] < q)) << "query " << q;
    full += hits == ns;
    padded += hits < ns;
  }
  EXPECT_GT(full, 0);  // both cases occur at this density
  EXPECT_GT(padded, 0);
  std::printf("ball query r %.2f ns %lld on 2000 random points: %lld rows full, %lld padded\n", r,
              static_cast<long long>(ns), static_cast<long long>(full),
              static_cast<long long>(padded));
}

TEST(BallQuery, HandExampleBoundaryAndNoHit) {
  // Hits of a ball of radius 1 around the origin: 1 (distance exactly 1, included), 3 and 4.
  const Cloud c = {5, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0, 0.5f, -0.5f, 0.5f, 0, 3, 3, 3};
  const Cloud q = {0, 0, 0, 10, 10, 10};
  EXPECT_EQ(ball_query(view(c), view(q), 1.f, 5),
            (std::vector<int64_t>{1, 3, 4, 1, 1, 0, 0, 0, 0, 0}));
  EXPECT_EQ(ball_query(view(c), view(q), 1.f, 2), (std::vector<int64_t>{1, 3, 0, 0}));
  // Just under the boundary: 1 drops out.
  EXPECT_EQ(ball_query(view(c), view(q), std::nextafter(1.f, 0.f), 3),
            (std::vector<int64_t>{3, 4, 3, 0, 0, 0}));
  // A ball holding every point: the first ns indices.
  EXPECT_EQ(ball_query(view(c), view(q), 100.f, 4), (std::vector<int64_t>{0, 1, 2, 3, 0, 1, 2, 3}));
  // Coincident points: index order among equals.
  const Cloud same(3 * 40, 0.25f);
  const auto all = ball_query(view(same), view(same), 0.01f, 32);
  for (int64_t j = 0; j < 32; ++j) EXPECT_EQ(all[5 * 32 + j], j);
  EXPECT_TRUE(ball_query(view(c), {nullptr, 0}, 1.f, 4).empty());
}

TEST(BallQuery, RejectsBadArguments) {
  const Cloud c = random_cloud(10, 1);
  EXPECT_THROW(ball_query(view(c), view(c), 0.f, 4), InvalidInputError);
  EXPECT_THROW(ball_query(view(c), view(c), -0.1f, 4), InvalidInputError);
  EXPECT_THROW(ball_query(view(c), view(c), std::nanf(""), 4), InvalidInputError);
  EXPECT_THROW(ball_query(view(c), view(c), 0.1f, 0), InvalidInputError);
  EXPECT_THROW(ball_query({nullptr, 3}, view(c), 0.1f, 4), InvalidInputError);
  EXPECT_THROW(ball_query(view(c), {c.data(), -2}, 0.1f, 4), InvalidInputError);
  EXPECT_THROW(ball_query({nullptr, 0}, view(c), 0.1f, 4), InvalidInputError);
}

// ---- kNN ----

TEST(Knn, GridTiesResolvedByIndexSelfFirst) {
  const Cloud g = shuffled_grid(10, 9, 8, 11);
  const KdTree tree(view(g));
  // k 7: self + the 6 axis neighbours of an interior point; 10 and 20 cut through ties (the 12
  // neighbours at distance 2, the 8 at distance 3) that only the index can resolve.
  for (int64_t k : {1, 7, 10, 20, 33}) {
    std::vector<float> d, want_d;
    const auto got = tree.knn(view(g), k, &d);
    ASSERT_EQ(got, brute_knn(g, g, k, &want_d)) << "k " << k;
    ASSERT_EQ(d, want_d);
    for (int64_t q = 0; q < 720; ++q) {
      EXPECT_EQ(got[q * k], q);
      EXPECT_EQ(d[q * k], 0.f);
      for (int64_t j = 1; j < k; ++j) {
        const int64_t a = q * k + j - 1, b = a + 1;
        ASSERT_TRUE(d[a] < d[b] || (d[a] == d[b] && got[a] < got[b])) << "query " << q;
      }
    }
  }
  // Off-grid queries at the centres of cells: 8 corners at distance 0.75 each.
  Cloud mid;
  for (int i = 0; i < 9; ++i) mid.insert(mid.end(), {i + 0.5f, 3.5f, 0.5f * i});
  EXPECT_EQ(tree.knn(view(mid), 5), brute_knn(g, mid, 5, nullptr));
  // Coincident points: all at distance 0, index order.
  const Cloud same(3 * 50, -2.f);
  EXPECT_EQ(knn(view(same), {same.data() + 30, 1}, 6), (std::vector<int64_t>{0, 1, 2, 3, 4, 5}));
}

TEST(Knn, MatchesBruteForceOnRandomClouds) {
  const Cloud c = random_cloud(4000, 21, -1.f, 1.f);
  Cloud queries = c;  // the points themselves (self first) and 500 others; >= 2048 queries
  const Cloud off = random_cloud(500, 22, -1.5f, 1.5f);
  queries.insert(queries.end(), off.begin(), off.end());
  const KdTree tree(view(c));
  for (int64_t k : {1, 3, 16, 64}) {
    std::vector<float> d, want_d;
    ASSERT_EQ(tree.knn(view(queries), k, &d), brute_knn(c, queries, k, &want_d)) << "k " << k;
    ASSERT_EQ(d, want_d) << "k " << k;
  }
  // Small calls (one thread), the one-shot function, and k = N.
  const Cloud few = random_cloud(100, 23);
  EXPECT_EQ(knn(view(c), view(few), 16), brute_knn(c, few, 16, nullptr));
  EXPECT_EQ(knn(view(few), view(few), 100), brute_knn(few, few, 100, nullptr));
}

TEST(Knn, RejectsBadArguments) {
  const Cloud c = random_cloud(10, 1);
  const KdTree tree(view(c));
  EXPECT_THROW(tree.knn(view(c), 11), InvalidInputError);
  EXPECT_THROW(tree.knn(view(c), 0), InvalidInputError);
  EXPECT_THROW(tree.knn({nullptr, 2}, 3), InvalidInputError);
  EXPECT_THROW(KdTree({nullptr, 4}), InvalidInputError);
  EXPECT_THROW(knn({nullptr, 0}, view(c), 1), InvalidInputError);  // k 1 > N 0
  EXPECT_TRUE(tree.knn({nullptr, 0}, 3).empty());
  KdTree moved(view(c));
  KdTree other = std::move(moved);
  EXPECT_EQ(other.knn(view(c), 2), brute_knn(c, c, 2, nullptr));
}

// ---- 3-NN interpolation ----

TEST(ThreeNnInterpolation, WeightsFromTheThreeNearest) {
  const Cloud known = random_cloud(500, 31);
  const Cloud unknown = random_cloud(2100, 32, -0.1f, 1.1f);
  std::vector<float> d2;
  const auto nn = brute_knn(known, unknown, 3, &d2);
  const Interpolation sq_w = three_nn_interpolation(view(known), view(unknown), true);
  const Interpolation eu_w = three_nn_interpolation(view(known), view(unknown), false);
  EXPECT_EQ(sq_w.index, nn);
  EXPECT_EQ(eu_w.index, nn);
  int64_t sharper = 0;
  for (int64_t q = 0; q < 2100; ++q) {
    double s_sq = 0, s_eu = 0;
    float r_sq[3], r_eu[3];
    for (int j = 0; j < 3; ++j) {
      r_sq[j] = 1.f / (d2[3 * q + j] + 1e-8f);
      r_eu[j] = 1.f / (std::sqrt(d2[3 * q + j]) + 1e-8f);
      s_sq += sq_w.weight[3 * q + j];
      s_eu += eu_w.weight[3 * q + j];
    }
    EXPECT_NEAR(s_sq, 1.0, 1e-6);
    EXPECT_NEAR(s_eu, 1.0, 1e-6);
    for (int j = 0; j < 3; ++j) {
      EXPECT_FLOAT_EQ(sq_w.weight[3 * q + j], r_sq[j] / (r_sq[0] + r_sq[1] + r_sq[2]));
      EXPECT_FLOAT_EQ(eu_w.weight[3 * q + j], r_eu[j] / (r_eu[0] + r_eu[1] + r_eu[2]));
    }
    // Squared distances favour the nearest neighbour more than Euclidean ones.
    if (d2[3 * q] < d2[3 * q + 2]) {
      EXPECT_GT(sq_w.weight[3 * q], eu_w.weight[3 * q]);
      EXPECT_LT(sq_w.weight[3 * q + 2], eu_w.weight[3 * q + 2]);
      ++sharper;
    }
  }
  EXPECT_GT(sharper, 2000);
}

TEST(ThreeNnInterpolation, CoincidingAndFewKnownPoints) {
  const Cloud known = random_cloud(50, 41);
  const Cloud at = gather(known, {7, 23});
  for (bool squared : {true, false}) {
    const Interpolation w = three_nn_interpolation(view(known), view(at), squared);
    EXPECT_EQ(w.index[0], 7);
    EXPECT_EQ(w.index[3], 23);
    EXPECT_GT(w.weight[0], 1.f - 1e-5f);
    EXPECT_GT(w.weight[3], 1.f - 1e-5f);
  }
  // One known point: all three neighbours are it, the weights 1/3 (its value is copied).
  const Cloud one = {0.5f, 0.5f, 0.5f};
  const Cloud q = {0, 0, 0, 1, 2, 3};
  const Interpolation w1 = three_nn_interpolation(view(one), view(q), true);
  EXPECT_EQ(w1.index, (std::vector<int64_t>(6, 0)));
  for (float v : w1.weight) EXPECT_FLOAT_EQ(v, 1.f / 3.f);
  // Two known points: the nearer, then the other repeated with its weight.
  const Cloud two = {0, 0, 0, 2, 0, 0};
  const Cloud p = {0.5f, 0, 0};
  const Interpolation w2 = three_nn_interpolation(view(two), view(p), false);
  EXPECT_EQ(w2.index, (std::vector<int64_t>{0, 1, 1}));
  const float a = 1.f / (0.5f + 1e-8f), b = 1.f / (1.5f + 1e-8f);
  EXPECT_FLOAT_EQ(w2.weight[0], a / (a + 2 * b));
  EXPECT_FLOAT_EQ(w2.weight[1], b / (a + 2 * b));
  EXPECT_FLOAT_EQ(w2.weight[2], b / (a + 2 * b));
  EXPECT_THROW(three_nn_interpolation({nullptr, 0}, view(p), true), InvalidInputError);
  EXPECT_TRUE(three_nn_interpolation(view(two), {nullptr, 0}, true).index.empty());
}

// ---- a corpus mesh: Spot's face centres, as the models see them ----

TEST(PointOpsOnSpot, FaceCentresFpsAndBallQueryMatchBruteForce) {
  LoadOptions lo;
  lo.load_images = false;
  const TexturedMesh mesh =
      load_mesh(test::corpus_mesh("keenan-crane/spot/spot_triangulated.obj"), lo);
  // As prepare_network_inputs: positions normalised to the unit ball, then face centroids.
  const std::vector<float> p =
      apply_normalization(mesh.positions, network_normalization(mesh.positions));
  const Cloud centres = compute_face_geometry(p, mesh.faces).centers;
  const int64_t f = centres.size() / 3;
  ASSERT_EQ(f, mesh.num_faces());
  ASSERT_GE(f, 1024);
  const auto fps = farthest_point_sampling(view(centres), 1024);
  ASSERT_EQ(fps, brute_fps(centres, 1024, 0));
  const Cloud sampled = gather(centres, fps);
  const auto ball = ball_query(view(centres), view(sampled), 0.1f, 32);
  ASSERT_EQ(ball, brute_ball(centres, sampled, 0.1f, 32));
  int64_t full = 0;
  for (int64_t q = 0; q < 1024; ++q) full += ball[q * 32 + 31] != ball[q * 32];
  EXPECT_GT(full, 0);
  const auto nn = knn(view(centres), view(sampled), 16);
  EXPECT_EQ(nn, brute_knn(centres, sampled, 16, nullptr));
  std::printf("spot: %lld face centres, FPS 1024, ball r 0.1 ns 32: %lld of 1024 balls full\n",
              static_cast<long long>(f), static_cast<long long>(full));
}

}  // namespace
}  // namespace texsal::geometry
