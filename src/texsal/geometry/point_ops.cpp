// Point-cloud operators (point_ops.h). Every distance is squared_distance() below, and every
// neighbour search recomputes it for its candidates, so FPS, ball query and kNN agree to the bit
// with a brute-force loop that uses the same expression; the kd-tree (nanoflann) only prunes, with
// a small slack on its bound so that float rounding in its box distances never drops a candidate.
#include "texsal/geometry/point_ops.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <nanoflann.hpp>
#include <string>
#include <utility>

#include "texsal/mesh/error.h"
#include "texsal/util/parallel.h"

namespace texsal::geometry {
namespace {

/// The one distance of this module: (a-b)^2 summed over x, y, z in float, in that order.
inline float squared_distance(const float* a, const float* b) {
  const float dx = a[0] - b[0];
  const float dy = a[1] - b[1];
  const float dz = a[2] - b[2];
  return dx * dx + dy * dy + dz * dz;
}

/// A search bound a little above `d` (relative 1e-4 plus the smallest normal float): nanoflann
/// accepts a point only if its distance is strictly below the bound and prunes a box by an
/// incrementally updated float distance, so the exact bound could lose a tie or a point a few ulps
/// from it. Candidates are filtered exactly afterwards.
inline float slack(float d) {
  return d + d * 1e-4f + std::numeric_limits<float>::min();
}

/// Queries in this many per chunk; a call with fewer queries than kParallelQueries runs on the
/// calling thread (the thread start-up would cost more than it saves).
constexpr int64_t kQueryGrain = 256;
constexpr int64_t kParallelQueries = 2048;

int query_threads(int64_t queries) {
  return queries >= kParallelQueries ? resolve_threads(0) : 1;
}

/// Throws unless `v` is a usable [N,3] view with finite coordinates.
void check_points(const char* where, const char* name, PointsView v) {
  const std::string place = std::string(where) + ": " + name;
  if (v.size < 0) {
    throw InvalidInputError(place + " has a negative size (" + std::to_string(v.size) +
                            "); pass the number of points, N of the [N,3] array");
  }
  if (v.size > 0 && v.xyz == nullptr) {
    throw InvalidInputError(place + " has " + std::to_string(v.size) +
                            " points but a null xyz pointer; pass the [N,3] array");
  }
  if (v.size > int64_t{std::numeric_limits<uint32_t>::max()}) {
    throw InvalidInputError(place + " has " + std::to_string(v.size) +
                            " points, more than the 4294967295 the kd-tree indexes");
  }
  for (int64_t i = 0; i < 3 * v.size; ++i) {
    if (!std::isfinite(v.xyz[i])) {
      throw InvalidInputError(place + ": point " + std::to_string(i / 3) + " has a non-finite " +
                              "xyz"[i % 3] + " coordinate (" + std::to_string(v.xyz[i]) +
                              "); remove or fix it before sampling or searching");
    }
  }
}

/// nanoflann's dataset adaptor over a PointsView.
struct Cloud {
  const float* xyz = nullptr;
  size_t n = 0;
  size_t kdtree_get_point_count() const { return n; }
  float kdtree_get_pt(uint32_t i, size_t dim) const { return xyz[3 * size_t{i} + dim]; }
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const {
    return false;
  }
};

using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Cloud, float>,
                                                 Cloud, 3, uint32_t>;
constexpr size_t kLeafSize = 10;

/// nanoflann result set of ball_query: every point with squared_distance <= r2, unordered.
class BallCollector {
 public:
  BallCollector(const float* points, const float* query, float r2, std::vector<uint32_t>& hits)
      : points_(points), query_(query), r2_(r2), bound_(slack(r2)), hits_(hits) {
    hits_.clear();
  }
  float worstDist() const { return bound_; }
  bool full() const { return true; }
  bool addPoint(float, uint32_t index) {
    if (squared_distance(query_, points_ + 3 * size_t{index}) <= r2_) hits_.push_back(index);
    return true;
  }

 private:
  const float* points_;
  const float* query_;
  float r2_;
  float bound_;
  std::vector<uint32_t>& hits_;
};

/// (distance, index) in the order of the kNN contract: distance, then lower index.
using Neighbor = std::pair<float, uint32_t>;

/// nanoflann result set of KdTree::knn: a max-heap of the k smallest (distance, index) pairs seen.
/// While the heap is not full the bound is infinite; then it is slack(k-th distance), so that a
/// point tying with the k-th one still reaches addPoint and wins if its index is lower.
class KnnCollector {
 public:
  KnnCollector(const float* points, const float* query, size_t k, std::vector<Neighbor>& heap)
      : points_(points), query_(query), k_(k), heap_(heap) {
    heap_.clear();
  }
  float worstDist() const { return bound_; }
  bool full() const { return heap_.size() == k_; }
  bool addPoint(float, uint32_t index) {
    const Neighbor n{squared_distance(query_, points_ + 3 * size_t{index}), index};
    if (heap_.size() < k_) {
      heap_.push_back(n);
      std::push_heap(heap_.begin(), heap_.end());
    } else if (n < heap_.front()) {
      std::pop_heap(heap_.begin(), heap_.end());
      heap_.back() = n;
      std::push_heap(heap_.begin(), heap_.end());
    } else {
      return true;
    }
    if (heap_.size() == k_) bound_ = slack(heap_.front().first);
    return true;
  }

 private:
  const float* points_;
  const float* query_;
  size_t k_;
  std::vector<Neighbor>& heap_;
  float bound_ = std::numeric_limits<float>::infinity();
};

/// FPS inner loop over [b, e): lowers min_d[i] to the squared distance to (cx, cy, cz) and returns
/// the largest min_d in the range (0 for an empty range; min_d is never negative). Plain loops over
/// separate x, y, z arrays so that the compiler vectorises them.
float fps_update(const float* __restrict x, const float* __restrict y, const float* __restrict z,
                 float* __restrict min_d, int64_t b, int64_t e, float cx, float cy, float cz) {
  // The maximum is taken over the bit patterns as int32: for floats >= 0 they order the same, and
  // an integer max reduction vectorises where a float one (NaN rules) does not.
  int32_t block_max = 0;
  for (int64_t i = b; i < e; ++i) {
    const float dx = x[i] - cx;
    const float dy = y[i] - cy;
    const float dz = z[i] - cz;
    const float d = dx * dx + dy * dy + dz * dz;
    const float m = d < min_d[i] ? d : min_d[i];
    min_d[i] = m;
    int32_t bits;
    std::memcpy(&bits, &m, sizeof bits);
    block_max = bits > block_max ? bits : block_max;
  }
  float out;
  std::memcpy(&out, &block_max, sizeof out);
  return out;
}

}  // namespace

std::vector<int64_t> farthest_point_sampling(PointsView points, int64_t count, int64_t start) {
  check_points("farthest_point_sampling", "points", points);
  const int64_t n = points.size;
  if (count < 1 || count > n) {
    throw InvalidInputError("farthest_point_sampling: cannot sample " + std::to_string(count) +
                            " points from " + std::to_string(n) +
                            "; the count must be between 1 and the number of points");
  }
  if (start < 0 || start >= n) {
    throw InvalidInputError("farthest_point_sampling: start index " + std::to_string(start) +
                            " is outside the " + std::to_string(n) + " points");
  }
  std::vector<float> x(n), y(n), z(n);
  for (int64_t i = 0; i < n; ++i) {
    x[i] = points.xyz[3 * i];
    y[i] = points.xyz[3 * i + 1];
    z[i] = points.xyz[3 * i + 2];
  }
  std::vector<float> min_d(n, std::numeric_limits<float>::infinity());
  std::vector<int64_t> out(count);
  out[0] = start;
  // Blocks: a vectorised pass updates a block and returns its maximum; only when that maximum
  // beats the best so far (strictly: lower blocks win ties) is the block scanned again for the
  // first index holding it.
  constexpr int64_t kBlock = 512;
  int64_t last = start;
  for (int64_t s = 1; s < count; ++s) {
    const float cx = x[last], cy = y[last], cz = z[last];
    float best = -1.f;
    int64_t best_i = 0;
    for (int64_t b = 0; b < n; b += kBlock) {
      const int64_t e = std::min(n, b + kBlock);
      const float m = fps_update(x.data(), y.data(), z.data(), min_d.data(), b, e, cx, cy, cz);
      if (m > best) {
        best = m;
        best_i = b;
        while (min_d[best_i] != m) ++best_i;
      }
    }
    out[s] = last = best_i;
  }
  return out;
}

std::vector<int64_t> ball_query(PointsView points, PointsView queries, float radius,
                                int64_t samples) {
  check_points("ball_query", "points", points);
  check_points("ball_query", "queries", queries);
  if (!(radius > 0.f) || !std::isfinite(radius)) {
    throw InvalidInputError("ball_query: radius " + std::to_string(radius) +
                            " must be a finite number > 0");
  }
  if (samples < 1) {
    throw InvalidInputError("ball_query: samples " + std::to_string(samples) +
                            " must be at least 1 (the neighbours kept per query)");
  }
  const int64_t m = queries.size;
  std::vector<int64_t> out(static_cast<size_t>(m * samples), 0);
  if (m == 0) return out;
  if (points.size == 0) {
    throw InvalidInputError("ball_query: " + std::to_string(m) +
                            " queries but no points to search; pass a non-empty cloud");
  }
  const Cloud cloud{points.xyz, static_cast<size_t>(points.size)};
  const Tree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(kLeafSize));
  const float r2 = radius * radius;
  const nanoflann::SearchParams params(0, 0.f, false);
  parallel_chunks(m, query_threads(m), kQueryGrain, [&](int64_t b, int64_t e, int) {
    std::vector<uint32_t> hits;
    for (int64_t q = b; q < e; ++q) {
      const float* query = queries.xyz + 3 * q;
      BallCollector collector(points.xyz, query, r2, hits);
      tree.findNeighbors(collector, query, params);
      if (hits.empty()) continue;  // no point in the ball: 0 in every slot
      // The first `samples` in index order; the missing slots repeat the first (lowest) one.
      const size_t keep = std::min(hits.size(), static_cast<size_t>(samples));
      std::partial_sort(hits.begin(), hits.begin() + keep, hits.end());
      int64_t* row = out.data() + q * samples;
      for (size_t j = 0; j < keep; ++j) row[j] = hits[j];
      std::fill(row + keep, row + samples, static_cast<int64_t>(hits[0]));
    }
  });
  return out;
}

struct KdTree::Impl {
  explicit Impl(PointsView points)
      : cloud{points.xyz, static_cast<size_t>(points.size)},
        tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(kLeafSize)) {}
  Cloud cloud;  // before `tree`, which keeps a reference to it
  Tree tree;
};

KdTree::KdTree(PointsView points) {
  check_points("KdTree", "points", points);
  impl_ = std::make_unique<Impl>(points);
}
KdTree::~KdTree() = default;
KdTree::KdTree(KdTree&&) noexcept = default;
KdTree& KdTree::operator=(KdTree&&) noexcept = default;

std::vector<int64_t> KdTree::knn(PointsView queries, int64_t k,
                                 std::vector<float>* squared_distances) const {
  if (!impl_) throw InvalidInputError("KdTree::knn: this tree was moved from; build a new one");
  check_points("KdTree::knn", "queries", queries);
  const int64_t n = static_cast<int64_t>(impl_->cloud.n);
  if (k < 1 || k > n) {
    throw InvalidInputError("KdTree::knn: cannot find k = " + std::to_string(k) +
                            " neighbours among " + std::to_string(n) +
                            " points; k must be between 1 and the number of points");
  }
  const int64_t m = queries.size;
  std::vector<int64_t> out(static_cast<size_t>(m * k));
  if (squared_distances) squared_distances->assign(static_cast<size_t>(m * k), 0.f);
  float* dist_out = squared_distances ? squared_distances->data() : nullptr;
  const float* points = impl_->cloud.xyz;
  const Tree& tree = impl_->tree;
  const nanoflann::SearchParams params;
  parallel_chunks(m, query_threads(m), kQueryGrain, [&](int64_t b, int64_t e, int) {
    std::vector<Neighbor> heap;
    heap.reserve(static_cast<size_t>(k));
    for (int64_t q = b; q < e; ++q) {
      const float* query = queries.xyz + 3 * q;
      KnnCollector collector(points, query, static_cast<size_t>(k), heap);
      tree.findNeighbors(collector, query, params);
      std::sort_heap(heap.begin(), heap.end());  // ascending (distance, index)
      for (int64_t j = 0; j < k; ++j) {
        out[q * k + j] = heap[j].second;
        if (dist_out) dist_out[q * k + j] = heap[j].first;
      }
    }
  });
  return out;
}

std::vector<int64_t> knn(PointsView points, PointsView queries, int64_t k,
                         std::vector<float>* squared_distances) {
  return KdTree(points).knn(queries, k, squared_distances);
}

Interpolation three_nn_interpolation(PointsView known, PointsView unknown, bool squared) {
  check_points("three_nn_interpolation", "known", known);
  check_points("three_nn_interpolation", "unknown", unknown);
  if (known.size == 0 && unknown.size > 0) {
    throw InvalidInputError("three_nn_interpolation: " + std::to_string(unknown.size) +
                            " unknown points but no known point to interpolate from");
  }
  const int64_t m = unknown.size;
  Interpolation r;
  r.index.resize(static_cast<size_t>(3 * m));
  r.weight.resize(static_cast<size_t>(3 * m));
  if (m == 0) return r;
  const int64_t k = std::min<int64_t>(3, known.size);
  std::vector<float> d2;
  const std::vector<int64_t> nn = KdTree(known).knn(unknown, k, &d2);
  for (int64_t q = 0; q < m; ++q) {
    float recip[3];
    float norm = 0.f;
    for (int64_t j = 0; j < 3; ++j) {
      const int64_t src = q * k + std::min(j, k - 1);  // fewer than 3 known: repeat the last
      const float d = squared ? d2[src] : std::sqrt(d2[src]);
      r.index[3 * q + j] = nn[src];
      recip[j] = 1.f / (d + 1e-8f);
      norm += recip[j];
    }
    for (int64_t j = 0; j < 3; ++j) r.weight[3 * q + j] = recip[j] / norm;
  }
  return r;
}

}  // namespace texsal::geometry
