// The cone-based Gaussian kernel (docs/design.md "Defaults"): a fixation sample with eye e and gaze
// direction g gives face f the weight dt * exp(-theta^2 / (2 sigma^2)), theta the angle at e
// between g and the ray to f's centre c_f, if theta <= cutoff_sigmas * sigma, f is front-facing
// (n_f . (e - c_f) > 0) and the segment e -> c_f is not blocked by other geometry.
//
// Cost: a bounding-sphere hierarchy over the face centres is traversed with a cone test, and
// subtrees whose faces all face away from the eye are skipped (a normal cone per node), so a sample
// touches only the nodes and front faces inside its cone (O(log #F + k) for k faces in the cone).
// No loop over all faces. Occlusion of a front-facing candidate: an Embree occlusion ray from the
// eye to its centre, cast in packets of 16; within a fixation, samples between two bracket samples
// reuse the brackets' tests where they agree (visibility_reuse_m, accumulate_fixation).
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
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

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
  /// --visibility-reuse (metres of eye motion, mesh frame): within a fixation, occlusion is tested
  /// exactly at "bracket" samples whose eyes are at most this far apart; a sample between two
  /// brackets takes a face's visibility from them when both agree and is tested itself when they
  /// differ (ConeKernel::accumulate_fixation). Visibility only changes where an occluding edge
  /// sweeps across a face centre, so it is wrong only where it flips and flips back within one
  /// bracket. 0 tests every sample exactly.
  double visibility_reuse_m = 0.03;
};

/// Bounding-sphere tree over points (face centres), for cone queries. Immutable, thread-safe.
/// Points are kept in tree order: a "slot" k in [0, #P) is a position in that order and
/// index(k) the point's original index.
class CentreTree {
 public:
  /// `points` #P x 3. Optional `normals` #P x 3 (one per point, any length) give each node a cone
  /// of normals, so query_front can skip subtrees facing away. O(P log P).
  explicit CentreTree(const std::vector<float>& points, const std::vector<float>& normals = {},
                      int leaf_size = 16);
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
  /// As query_front, and passes the squared angle: visit(slot, index, theta2), theta2 =
  /// atan(t)^2 by its series t^2 (1 - 2 t^2 / 3 + 23 t^4 / 45) in t = tan(theta) = |q x dir| /
  /// (q . dir), q = point - eye (1e-11 relative at 3 deg; exact where acos of a float cosine loses
  /// precision). Computed four points at a time.
  template <typename Visit>
  void query_front_angle(const Eigen::Vector3f& eye, const Eigen::Vector3f& dir, float half_angle,
                         Visit&& visit) const {
    query_front_impl<true>(eye, dir, half_angle, visit);
  }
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
  template <bool kAngle, typename Visit>
  void query_front_impl(const Eigen::Vector3f& eye, const Eigen::Vector3f& dir, float half_angle,
                        Visit&& visit) const;
  std::vector<Node> nodes_;
  std::vector<int32_t> order_;
  std::vector<float> x_, y_, z_;     ///< points, by slot, + 3 padding zeros (4-wide loads)
  std::vector<float> nx_, ny_, nz_;  ///< normals, likewise (empty without normals)
};

/// One fixation sample for ConeKernel::accumulate_fixation, in the mesh's local frame.
struct KernelSample {
  Eigen::Vector3f eye = Eigen::Vector3f::Zero();
  Eigen::Vector3f dir = Eigen::Vector3f::UnitZ();  ///< any length > 0
  double dt = 0.0;                                 ///< seconds (the sample's weight)
  uint64_t id = 0;                                 ///< seeds the rays kernel
};

/// Occlusion results from one eye, by tree slot; valid where stamp == generation.
struct VisibilityTable {
  std::vector<uint8_t> visible;
  std::vector<uint32_t> stamp;
  uint32_t generation = 0;
  /// Sizes the table for `slots` slots and empties it, O(1) except on a resize or a wrap.
  void clear(size_t slots);
  bool has(int32_t k) const { return stamp[k] == generation; }
};

/// Per-thread working memory for ConeKernel, reused between calls so that no sample allocates.
/// Holds no state between calls that changes a result.
struct ConeScratch {
  std::vector<int32_t> cand;        ///< candidate slots of the samples of one bracket, flat
  std::vector<float> expo;          ///< per candidate: theta^2 / (2 sigma^2)
  std::vector<int64_t> cand_begin;  ///< per sample of the bracket: offset into cand (+ end)
  std::vector<int32_t> slots;       ///< slots to test from one eye
  std::vector<int32_t> end_slots;   ///< a bracket's candidate union, to test from its last eye
  std::vector<uint8_t> state;       ///< per candidate of one sample: 0 visible, 1 blocked
  std::vector<Ray> rays;
  std::vector<int32_t> ray_index;  ///< per ray: index of its candidate
  std::vector<uint8_t> occluded;   ///< per ray
  VisibilityTable start, end;      ///< tests at the first and the last eye of a bracket
  int64_t rays_cast = 0;           ///< occlusion rays cast so far (statistics)
  int64_t candidates = 0;          ///< front-facing candidates in the cone so far (statistics)
};

class ConeKernel {
 public:
  /// `scene` built on the normalised local positions; `centers`, `normals` #F x 3 in the same frame
  /// (geometry.h compute_face_geometry). The kernel keeps references to scene only.
  /// `metres_per_unit` converts visibility_reuse_m to the local frame (the stimulus radius_m).
  ConeKernel(const RaycastScene& scene, std::vector<float> centers, std::vector<float> normals,
             const ConeKernelOptions& options = {}, double metres_per_unit = 1.0);
  /// Adds dt * kernel to out[f] (#F) for one sample, every candidate's occlusion tested exactly;
  /// eye and dir in the local frame, dir any length > 0. `sample_id` seeds the rays kernel.
  /// Returns the number of faces that received weight. Thread-safe for distinct `out`/`scratch`.
  int64_t accumulate(const Eigen::Vector3f& eye, const Eigen::Vector3f& dir, double dt, double* out,
                     ConeScratch& scratch, uint64_t sample_id = 0) const;
  /// Adds the kernel of the samples[0..n) of one fixation (in time order) to out (#F). With
  /// occlusion and visibility_reuse_m > 0, the samples are cut into brackets: from a bracket sample
  /// a, the next one b is the furthest later sample (at most 64 on) whose eye, and those of all
  /// samples between, are within the reuse distance of a's. Every candidate face of the samples
  /// a..b-1 is tested from a's and b's eyes; a sample in between takes a face's visibility from
  /// those two tests where they agree and casts its own ray where they differ. The bracket samples
  /// are exact. Cost: about one ray per candidate per bracket instead of per sample. The result
  /// depends only on the samples (no state is carried between calls). Returns the faces weighted.
  int64_t accumulate_fixation(const KernelSample* samples, int64_t n, double* out,
                              ConeScratch& scratch) const;
  const ConeKernelOptions& options() const { return options_; }

 private:
  /// Tests s.slots[..] from `eye` into table t (occlusion rays to the face centres).
  void test_slots(const Eigen::Vector3f& eye, VisibilityTable& t, ConeScratch& s) const;
  /// The occlusion ray from `eye` to the centre of tree slot `k`.
  Ray visibility_ray(const Eigen::Vector3f& eye, int32_t k) const;
  /// Adds dt * exp(-expo[i]) for the candidates cand[0..nc) of one sample whose blocked[i] is 0
  /// (all when blocked is null). Returns the number of faces weighted.
  int64_t add_weights(double dt, const int32_t* cand, const float* expo, int64_t nc,
                      const uint8_t* blocked, double* out) const;
  template <typename Visit>
  void query(const Eigen::Vector3f& eye, const Eigen::Vector3f& dir, Visit&& visit) const;

  const RaycastScene& scene_;
  ConeKernelOptions options_;
  float reuse_local_ = 0.f;  ///< visibility_reuse_m in local units
  float cutoff_ = 0.f;       ///< radians
  float inv2s2_ = 0.f;       ///< 1 / (2 sigma^2), sigma in radians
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
  query_front_impl<false>(eye, dir, half_angle, visit);
}

template <bool kAngle, typename Visit>
void CentreTree::query_front_impl(const Eigen::Vector3f& eye, const Eigen::Vector3f& dir,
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
      // The same float expressions as a plain loop with Eigen (whose 3-sums are a0 + (a1 + a2)),
      // so the candidates are bit-for-bit those of that loop; four points at a time with SSE2.
#if defined(__SSE2__)
      const __m128 ex = _mm_set1_ps(eye.x()), ey = _mm_set1_ps(eye.y()), ez = _mm_set1_ps(eye.z());
      const __m128 dx = _mm_set1_ps(dir.x()), dy = _mm_set1_ps(dir.y()), dz = _mm_set1_ps(dir.z());
      const __m128 c2 = _mm_set1_ps(cos2), zero = _mm_setzero_ps();
      for (int32_t k0 = nd.begin; k0 < nd.end; k0 += 4) {  // the arrays are padded by 3
        const __m128 qx = _mm_sub_ps(_mm_loadu_ps(&x_[k0]), ex);
        const __m128 qy = _mm_sub_ps(_mm_loadu_ps(&y_[k0]), ey);
        const __m128 qz = _mm_sub_ps(_mm_loadu_ps(&z_[k0]), ez);
        const __m128 qd =
            _mm_add_ps(_mm_mul_ps(qx, dx), _mm_add_ps(_mm_mul_ps(qy, dy), _mm_mul_ps(qz, dz)));
        const __m128 qq =
            _mm_add_ps(_mm_mul_ps(qx, qx), _mm_add_ps(_mm_mul_ps(qy, qy), _mm_mul_ps(qz, qz)));
        const __m128 nq = _mm_add_ps(_mm_mul_ps(_mm_loadu_ps(&nx_[k0]), qx),
                                     _mm_add_ps(_mm_mul_ps(_mm_loadu_ps(&ny_[k0]), qy),
                                                _mm_mul_ps(_mm_loadu_ps(&nz_[k0]), qz)));
        const __m128 in =
            _mm_and_ps(_mm_and_ps(_mm_cmpgt_ps(qd, zero),
                                  _mm_cmpge_ps(_mm_mul_ps(qd, qd), _mm_mul_ps(c2, qq))),
                       _mm_cmplt_ps(nq, zero));
        int mask = _mm_movemask_ps(in);
        if (nd.end - k0 < 4) mask &= (1 << (nd.end - k0)) - 1;
        if (!mask) continue;
        alignas(16) float th2[4];
        if constexpr (kAngle) {
          // Eigen's cross product and squared norm, term by term.
          const __m128 cx = _mm_sub_ps(_mm_mul_ps(qy, dz), _mm_mul_ps(qz, dy));
          const __m128 cy = _mm_sub_ps(_mm_mul_ps(qz, dx), _mm_mul_ps(qx, dz));
          const __m128 cz = _mm_sub_ps(_mm_mul_ps(qx, dy), _mm_mul_ps(qy, dx));
          const __m128 cc =
              _mm_add_ps(_mm_mul_ps(cx, cx), _mm_add_ps(_mm_mul_ps(cy, cy), _mm_mul_ps(cz, cz)));
          const __m128 t2 = _mm_div_ps(cc, _mm_mul_ps(qd, qd));
          const __m128 poly =
              _mm_sub_ps(_mm_set1_ps(1.f),
                         _mm_mul_ps(t2, _mm_sub_ps(_mm_set1_ps(2.f / 3.f),
                                                   _mm_mul_ps(t2, _mm_set1_ps(23.f / 45.f)))));
          _mm_store_ps(th2, _mm_mul_ps(t2, poly));
        }
        while (mask) {
          const int lane = __builtin_ctz(static_cast<unsigned>(mask));
          mask &= mask - 1;
          if constexpr (kAngle) {
            visit(k0 + lane, order_[k0 + lane], th2[lane]);
          } else {
            visit(k0 + lane, order_[k0 + lane]);
          }
        }
      }
#else
      for (int32_t k = nd.begin; k < nd.end; ++k) {
        const Eigen::Vector3f q = point(k) - eye;
        const float qd = q.dot(dir);
        if (qd > 0.f && qd * qd >= cos2 * q.squaredNorm() && normal(k).dot(q) < 0.f) {
          if constexpr (kAngle) {
            const float t2 = q.cross(dir).squaredNorm() / (qd * qd);
            visit(k, order_[k], t2 * (1.f - t2 * (2.f / 3.f - t2 * (23.f / 45.f))));
          } else {
            visit(k, order_[k]);
          }
        }
      }
#endif
    } else {
      stack[top++] = nd.left;
      stack[top++] = nd.right;
    }
  }
}

}  // namespace texsal
