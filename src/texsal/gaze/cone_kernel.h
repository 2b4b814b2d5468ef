// The cone-based Gaussian kernel (DESIGN.md defaults): a fixation sample with eye e and gaze
// direction g gives face f the weight dt * exp(-theta^2 / (2 sigma^2)), theta the angle at e
// between g and the ray to f's centre c_f, if theta <= cutoff_sigmas * sigma, f is front-facing
// (n_f . (e - c_f) > 0) and the segment e -> c_f is not blocked by other geometry.
//
// Cost: a bounding-sphere hierarchy over the face centres is traversed with a cone test, so a
// sample touches only the nodes and faces inside its cone (O(log #F + k) for k faces in the cone,
// plus one occlusion ray per front-facing candidate, cast in packets of 16). No loop over all
// faces.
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
class CentreTree {
 public:
  /// `points` #P x 3. O(P log P).
  explicit CentreTree(const std::vector<float>& points, int leaf_size = 8);
  /// Calls visit(index) for every point p with angle(dir, p - eye) <= half_angle (radians, < pi/2),
  /// `dir` unit. Visits no point outside the cone; skips whole subtrees outside it.
  template <typename Visit>
  void query_cone(const Eigen::Vector3f& eye, const Eigen::Vector3f& dir, float half_angle,
                  Visit&& visit) const;
  int64_t num_nodes() const { return static_cast<int64_t>(nodes_.size()); }

 private:
  struct Node {
    Eigen::Vector3f center;
    float radius;
    int32_t begin, end;   ///< range in order_ (leaves)
    int32_t left, right;  ///< children, -1 for a leaf
  };
  int32_t build(int32_t begin, int32_t end, int leaf_size);
  std::vector<Node> nodes_;
  std::vector<int32_t> order_;
  std::vector<float> points_;  ///< #P x 3 in order_ order
};

/// Per-thread working memory for ConeKernel::accumulate, including the visibility cache.
struct ConeScratch {
  std::vector<int32_t> faces;
  std::vector<float> weights;
  std::vector<Ray> rays;
  std::vector<int32_t> ray_slot;  ///< index into faces of each ray
  std::vector<uint8_t> blocked;   ///< per entry of faces
  std::vector<uint8_t> occluded;  ///< per ray
  std::vector<uint8_t> visible;   ///< #F, valid where stamp == generation
  std::vector<uint32_t> stamp;    ///< #F
  uint32_t generation = 0;
  Eigen::Vector3f cache_eye = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity());
  int64_t rays_cast = 0;  ///< occlusion rays cast so far (statistics)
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
  std::vector<float> centers_, normals_;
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
        const Eigen::Vector3f q = Eigen::Map<const Eigen::Vector3f>(points_.data() + 3 * k) - eye;
        const float qd = q.dot(dir);
        if (qd > 0.f && qd * qd >= cos2 * q.squaredNorm()) visit(order_[k]);
      }
    } else {
      stack[top++] = nd.left;
      stack[top++] = nd.right;
    }
  }
}

}  // namespace texsal
