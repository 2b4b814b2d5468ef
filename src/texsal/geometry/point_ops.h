// Point-cloud operators the comparison models need (docs/models.md), without torch: farthest-point
// sampling, ball query, k-nearest neighbours and 3-nearest inverse-distance interpolation. Every
// result is deterministic: ties are broken by the lower point index, and nothing is random.
//
// Points are row-major [N,3] float arrays (a NetworkInputs' `centers`, for instance). Indices are
// int64 (they become LibTorch index tensors without a copy).
//
// Every distance is the squared one, (a-b)^2 summed over x, y, z in float in that order; the
// neighbour searches recompute it for each kd-tree candidate, so their results equal a brute-force
// loop over the same expression (tests/geometry checks it). Every function throws
// InvalidInputError, naming the argument, for a view with a negative size, a null pointer with
// size > 0, a non-finite coordinate or more than 2^32 - 1 points. ball_query and knn spread large
// query sets (2048 or more) over the hardware threads; the result does not depend on the thread
// count.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

namespace texsal::geometry {

/// A view of N points, [N,3] row-major.
struct PointsView {
  const float* xyz = nullptr;
  int64_t size = 0;
};

/// Farthest-point sampling: `count` indices into `points`, the first `start`, each next one the
/// point whose squared distance to the chosen set is largest (lowest index on ties). O(N count),
/// single-threaded. A cloud with fewer than `count` distinct positions repeats indices once every
/// distance is 0 (the lowest index then wins). Throws InvalidInputError when count > N or
/// count < 1 (the message names both numbers), or when start is not in [0, N).
std::vector<int64_t> farthest_point_sampling(PointsView points, int64_t count, int64_t start = 0);

/// Ball query with the PointNet++ reference semantics (not "nearest K in the radius"): for each
/// query, the first `samples` point indices **in index order** whose squared distance to the query
/// is <= radius^2; missing slots repeated with the first hit. A query with no point in its ball
/// (possible only when the query is not one of the points) gets index 0 in every slot, as the
/// reference does. [M, samples]. A kd-tree radius search, its hits sorted by index. Throws
/// InvalidInputError for radius <= 0 or not finite, samples < 1, or queries with no points.
std::vector<int64_t> ball_query(PointsView points, PointsView queries, float radius,
                                int64_t samples);

/// A kd-tree over points for repeated kNN queries (nanoflann). The points must outlive it.
class KdTree {
 public:
  explicit KdTree(PointsView points);
  ~KdTree();
  KdTree(KdTree&&) noexcept;
  KdTree& operator=(KdTree&&) noexcept;

  /// The k nearest points of each query by squared distance, ascending, ties by lower index; a
  /// query that is one of the points finds itself first. [M, k] indices, and the squared
  /// distances [M, k] when `squared_distances` is given. Throws InvalidInputError when k > N or
  /// k < 1, or when the tree was moved from.
  std::vector<int64_t> knn(PointsView queries, int64_t k,
                           std::vector<float>* squared_distances = nullptr) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// One-shot kNN (builds a KdTree).
std::vector<int64_t> knn(PointsView points, PointsView queries, int64_t k,
                         std::vector<float>* squared_distances = nullptr);

/// 3-nearest inverse-distance interpolation weights from `known` to `unknown` points, as the
/// PointNet++ feature propagation: the 3 nearest known points of each unknown one, weights
/// 1/(d + 1e-8) normalised to sum 1, where d is the squared distance (`squared` true: the
/// yanx27 PointNet++ code) or the Euclidean one (false: pointops, Point Transformer). With fewer
/// than 3 known points, the missing neighbours repeat the last found one (the reference repeats
/// a single known point): a neighbour and its weight are repeated alike, so one known point gets
/// 1/3 in each slot, and two get (w0, w1, w1) normalised. Throws InvalidInputError when there are
/// unknown points but no known one. [M,3] each.
struct Interpolation {
  std::vector<int64_t> index;
  std::vector<float> weight;
};
Interpolation three_nn_interpolation(PointsView known, PointsView unknown, bool squared);

}  // namespace texsal::geometry
