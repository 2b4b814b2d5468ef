// The cone-based Gaussian kernel (DESIGN.md defaults): a fixation sample with eye e and gaze
// direction g gives face f the weight dt * exp(-theta^2 / (2 sigma^2)), theta the angle at e
// between g and the ray to f's centre c_f, if theta <= cutoff_sigmas * sigma, f is front-facing
// (n_f . (e - c_f) > 0) and the segment e -> c_f is not blocked by other geometry.
//
// Cost: a bounding-sphere hierarchy over the face centres is traversed with a cone test, and
// subtrees whose faces all face away from the eye are skipped (a normal cone per node), so a sample
// touches only the nodes and front faces inside its cone (O(log #F + k) for k faces in the cone).
// No loop over all faces. Occlusion of a front-facing candidate: the visibility cache
// (visibility_reuse_m), else an Embree occlusion ray from the eye, cast in packets of 16.
//
// `--kernel rays` (KernelType::kRays) instead casts rays_per_sample rays per sample with directions
// drawn from the same Gaussian (truncated at the cutoff) and gives dt / rays_per_sample to the face
// each ray hits first (front side only): a Monte Carlo estimate weighted by solid angle rather than
// by face centre; visibility is implicit.
//
// Everything is in the mesh's normalised local frame (stimulus.h).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "texsal/raycast/scene.h"

namespace texsal {

enum class KernelType { kCone, kRays };

struct ConeKernelOptions {
  KernelType type = KernelType::kCone;  ///< --kernel cone|rays
  double sigma_deg = 1.0;               ///< --sigma
  double cutoff_sigmas = 3.0;           ///< --cutoff (in sigmas)
  bool occlusion = true;                ///< false only for tests and ablations
  int rays_per_sample = 64;             ///< --rays-per-sample, kRays only
  uint64_t seed = 1;                    ///< kRays only
  /// --visibility-reuse: consecutive samples (on one thread) whose eyes are within this many metres
  /// of the eye where a face's visibility was last tested reuse that test instead of casting again.
  /// Visibility only changes where an occluding edge sweeps across a face centre, so 1 cm of eye
  /// motion changes few faces at headset distances, and it saves most occlusion rays (samples come
  /// every ~4 mm of walking or turntable motion). 0 tests every sample exactly.
  double visibility_reuse_m = 0.01;
};

/// Bounding-sphere tree over points (face centres), for cone queries. Immutable, thread-safe.
/// Points are kept in tree order: a "slot" k in [0, #P) is a position in that order and
/// index(k) the point's original index.
class CentreTree {
 public:
  /// `points` #P x 3. Optional `normals` #P x 3 (one per point, any length) give each node a cone
  /// of normals, so query_front can skip subtrees facing away. O(P log P).
  explicit CentreTree(const std::vector<float>& points, const std::vector<float>& normals = {},
                      int leaf_size = 8);
  /// Calls visit(index) for every point p with angle(dir, p - eye) <= half_angle (radians, < pi/2),
  /// `dir` unit. Visits no point outside the cone; skips whole subtrees outside it.
  template <typename Visit>
  void query_cone(const Eigen::Vector3f& eye, const Eigen::Vector3f& dir, float half_angle,
                  Visit&& visit) const;
  /// As query_cone, restricted to front-facing points (normal . (p - eye) < 0; needs normals), and
  /// calls visit(slot, index). Skips subtrees whose normal cone proves them all back-facing.
  template <typename Visit>
  void query_front(const Eigen::Vector3f& eye, const Eigen::Vector3f& dir, float half_angle,
                   Visit&& visit) const;
  int32_t index(int32_t k) const { return order_[k]; }
  Eigen::Vector3f point(int32_t k) const { return {x_[k], y_[k], z_[k]}; }
  Eigen::Vector3f normal(int32_t k) const { return {nx_[k], ny_[k], nz_[k]}; }
  int32_t size() const { return static_cast<int32_t>(order_.size()); }
  int64_t num_nodes() const { return static_cast<int64_t>(nodes_.size()); }

 private:
  struct Node {
    Eigen::Vector3f center;
    float radius;                                    ///< bounds the node's points
    Eigen::Vector3f axis = Eigen::Vector3f::Zero();  ///< normal cone: every non-zero normal n
    float cone_cos = -2.f;  ///< has n . axis >= cone_cos |n| (-2: no cone with cone_cos > 0)
    float cone_sin = 0.f;   ///< sqrt(1 - cone_cos^2)
    int32_t begin, end;     ///< slots (leaves)
    int32_t left, right;    ///< children, -1 for a leaf
  };
  int32_t build(int32_t begin, int32_t end, int leaf_size, const std::vector<float>& points);
  std::vector<Node> nodes_;
  std::vector<int32_t> order_;
  std::vector<float> x_, y_, z_;     ///< points, by slot
  std::vector<float> nx_, ny_, nz_;  ///< normals, by slot (empty without normals)
};

/// Per-thread working memory for ConeKernel::accumulate, including the visibility cache. The
/// per-face arrays are indexed by tree slot (CentreTree), not by face.
struct ConeScratch {
  std::vector<int32_t> cand;   ///< front-facing candidate slots in the cone
  std::vector<uint8_t> state;  ///< per candidate: 0 visible, 1 blocked, 2 waiting for a ray
  std::vector<Ray> rays;
  std::vector<int32_t> ray_slot;  ///< index into cand of each ray
  std::vector<uint8_t> occluded;  ///< per ray
  /// The cache: where stamp == generation, visible[k] was tested from an eye within the reuse
  /// distance of cache_eye, the eye that opened the generation.
  std::vector<uint8_t> visible;
  std::vector<uint32_t> stamp;
  uint32_t generation = 1;
  Eigen::Vector3f cache_eye = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity());
  int64_t rays_cast = 0;   ///< occlusion rays cast so far (statistics)
  int64_t candidates = 0;  ///< front-facing candidates in the cone so far (statistics)
  /// Empties the cache in O(1). GazeProcessor calls it at the start of every chunk of samples when
  /// one log is split over threads, so a chunk's result does not depend on the thread that ran it.
  void forget();
};

class ConeKernel {
 public:
  /// `scene` built on the normalised local positions; `centers`, `normals` #F x 3 in the same frame
  /// (geometry.h compute_face_geometry). The kernel keeps references to scene only.
  /// `metres_per_unit` converts visibility_reuse_m to the local frame (the stimulus radius_m).
  ConeKernel(const RaycastScene& scene, std::vector<float> centers, std::vector<float> normals,
             const ConeKernelOptions& options = {}, double metres_per_unit = 1.0);
  /// Adds dt * kernel to out[f] (#F) for one sample; eye and dir in the local frame, dir any
  /// length > 0. `sample_id` seeds the rays kernel. Returns the number of faces that received
  /// weight. Thread-safe for distinct `out`/`scratch`.
  int64_t accumulate(const Eigen::Vector3f& eye, const Eigen::Vector3f& dir, double dt, double* out,
                     ConeScratch& scratch, uint64_t sample_id = 0) const;
  const ConeKernelOptions& options() const { return options_; }

 private:
  const RaycastScene& scene_;
  ConeKernelOptions options_;
  float reuse_local_ = 0.f;  ///< visibility_reuse_m in local units
  CentreTree tree_;
};

template <typename Visit>
void CentreTree::query_cone(const Eigen::Vector3f& eye, const Eigen::Vector3f& dir,
                            float half_angle, Visit&& visit) const {
  if (nodes_.empty()) return;
  const float cos_a = std::cos(half_angle), sin_a = std::sin(half_angle);
  const float cos2 = cos_a * cos_a;
  int32_t stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& nd = nodes_[stack[--top]];
    // Cull a sphere lying wholly outside the half-space that contains the cone, in the plane of
    // the axis and the sphere centre: signed distance p cos(a) - x sin(a) > r (x along the axis,
    // p across it). Conservative: the cone is inside every such half-space.
    const Eigen::Vector3f v = nd.center - eye;
    const float x = v.dot(dir);
    const float p = std::sqrt(std::max(0.f, v.squaredNorm() - x * x));
    if (p * cos_a - x * sin_a > nd.radius) continue;
    if (nd.left < 0) {
      for (int32_t k = nd.begin; k < nd.end; ++k) {
        const Eigen::Vector3f q = point(k) - eye;
        const float qd = q.dot(dir);
        if (qd > 0.f && qd * qd >= cos2 * q.squaredNorm()) visit(order_[k]);
      }
    } else {
      stack[top++] = nd.left;
      stack[top++] = nd.right;
    }
  }
}

template <typename Visit>
void CentreTree::query_front(const Eigen::Vector3f& eye, const Eigen::Vector3f& dir,
                             float half_angle, Visit&& visit) const {
  if (nodes_.empty() || nx_.empty()) return;
  const float cos_a = std::cos(half_angle), sin_a = std::sin(half_angle);
  const float cos2 = cos_a * cos_a;
  int32_t stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& nd = nodes_[stack[--top]];
    const Eigen::Vector3f v = nd.center - eye;
    const float x = v.dot(dir);
    const float vv = v.squaredNorm();
    // Outside the cone, as in query_cone (p cos(a) - x sin(a) > r), squared to avoid the sqrt.
    const float rhs = nd.radius + x * sin_a;
    if (rhs < 0.f || std::max(0.f, vv - x * x) * cos2 > rhs * rhs) continue;
    // All back-facing: for a unit normal u within the node's cone (half-angle b about axis) and a
    // point c within radius r of the centre m, u.(c - e) >= |m - e| cos(g + b) - r, g =
    // angle(axis, m - e), and |m - e| cos(g + b) = av cos(b) - w sin(b) with av = axis.(m - e),
    // w = |axis x (m - e)|. Cull when that exceeds r (with a margin for rounding), i.e. when
    // a = av cos(b) - r' > 0 and w^2 sin(b)^2 < a^2: no sqrt. Zero normals are never
    // front-facing and are left out of the cones.
    if (nd.cone_cos > -1.5f) {
      const float av = nd.axis.dot(v);
      const float a = av * nd.cone_cos - nd.radius * (1.f + 1e-4f) - 1e-5f * std::abs(av);
      if (a > 0.f && std::max(0.f, vv - av * av) * (nd.cone_sin * nd.cone_sin) < a * a) continue;
    }
    if (nd.left < 0) {
      // The same float expressions (and Eigen's order of the sums) as the original kernel, so the
      // candidates are bit-for-bit those of a plain loop with these tests.
      for (int32_t k = nd.begin; k < nd.end; ++k) {
        const Eigen::Vector3f q = point(k) - eye;
        const float qd = q.dot(dir);
        if (qd > 0.f && qd * qd >= cos2 * q.squaredNorm() && normal(k).dot(q) < 0.f)
          visit(k, order_[k]);
      }
    } else {
      stack[top++] = nd.left;
      stack[top++] = nd.right;
    }
  }
}

}  // namespace texsal
