// A bounding-volume hierarchy over triangles for closest-point queries (the quality report and
// the saliency transfer; Embree is not used by this module). Median split on the longest axis of
// the centroid box, leaves of up to 4 triangles; queries descend nearer child first and prune by
// box distance. Build O(#F log #F), query about O(log #F) on well-spread meshes.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace texsal {

struct ClosestPoint {
  int32_t face = -1;  ///< -1 if the BVH is empty
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d barycentric = Eigen::Vector3d::Zero();  ///< weights of corners 0, 1, 2
  double distance_squared = 0.0;
};

/// The closest point of triangle (a, b, c) to p, with barycentric weights (Ericson, Real-Time
/// Collision Detection 5.1.5). Degenerate triangles are handled (the closest point of an edge or
/// vertex is returned).
ClosestPoint closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b, const Eigen::Vector3d& c);

class TriangleBvh {
 public:
  TriangleBvh() = default;
  /// `positions` #V x 3, `faces` #F x 3 (copied; the BVH owns its data).
  TriangleBvh(const std::vector<float>& positions, const std::vector<int32_t>& faces);

  /// The closest point over all triangles; face = -1 when there are none.
  ClosestPoint closest(const Eigen::Vector3d& p) const { return closest(p, nullptr); }
  /// The closest point over the triangles that face the same side as `facing` (normal . facing
  /// > 0; degenerate triangles face no side): the same surface, not the back of a thin sheet or
  /// the other layer of a two-sided one. face = -1 when no triangle does.
  ClosestPoint closest_facing(const Eigen::Vector3d& p, const Eigen::Vector3d& facing) const {
    return closest(p, &facing);
  }
  int32_t num_faces() const { return static_cast<int32_t>(faces_.size() / 3); }

 private:
  struct Node {
    Eigen::Vector3d lo, hi;
    int32_t left = -1;           ///< child index, or -1 for a leaf
    int32_t right = -1;          ///< child index (inner) or
    int32_t begin = 0, end = 0;  ///< range in order_ (leaf)
  };
  ClosestPoint closest(const Eigen::Vector3d& p, const Eigen::Vector3d* facing) const;
  int32_t build(int32_t begin, int32_t end, const std::vector<Eigen::Vector3d>& centroids);
  Eigen::Vector3d vertex(int32_t f, int c) const {
    const int32_t v = faces_[3 * f + c];
    return {positions_[3 * v], positions_[3 * v + 1], positions_[3 * v + 2]};
  }

  std::vector<double> positions_;
  std::vector<int32_t> faces_;
  std::vector<int32_t> order_;
  std::vector<Node> nodes_;
};

}  // namespace texsal
