#include "texsal/gaze/cone_kernel.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "texsal/mesh/error.h"

namespace texsal {

CentreTree::CentreTree(const std::vector<float>& points, int leaf_size) {
  const int32_t n = static_cast<int32_t>(points.size() / 3);
  order_.resize(n);
  std::iota(order_.begin(), order_.end(), 0);
  points_ = points;
  if (n == 0) return;
  nodes_.reserve(2 * static_cast<size_t>(n) / std::max(1, leaf_size) + 2);
  build(0, n, std::max(1, leaf_size));
  std::vector<float> sorted(points.size());
  for (int32_t k = 0; k < n; ++k)
    for (int c = 0; c < 3; ++c) sorted[3 * k + c] = points[3 * order_[k] + c];
  points_ = std::move(sorted);
}

int32_t CentreTree::build(int32_t begin, int32_t end, int leaf_size) {
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f hi = -lo;
  for (int32_t k = begin; k < end; ++k) {
    const Eigen::Vector3f p = Eigen::Map<const Eigen::Vector3f>(points_.data() + 3 * order_[k]);
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const int32_t id = static_cast<int32_t>(nodes_.size());
  Node nd;
  nd.center = 0.5f * (lo + hi);
  nd.radius = 0.f;
  for (int32_t k = begin; k < end; ++k) {
    const Eigen::Vector3f p = Eigen::Map<const Eigen::Vector3f>(points_.data() + 3 * order_[k]);
    nd.radius = std::max(nd.radius, (p - nd.center).norm());
  }
  nd.radius = nd.radius * (1.f + 1e-5f) + 1e-7f;
  nd.begin = begin;
  nd.end = end;
  nd.left = nd.right = -1;
  nodes_.push_back(nd);
  if (end - begin <= leaf_size) return id;
  int axis = 0;
  (hi - lo).maxCoeff(&axis);
  const int32_t mid = begin + (end - begin) / 2;
  std::nth_element(
      order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
      [&](int32_t a, int32_t b) { return points_[3 * a + axis] < points_[3 * b + axis]; });
  const int32_t left = build(begin, mid, leaf_size);
  const int32_t right = build(mid, end, leaf_size);
  nodes_[id].left = left;
  nodes_[id].right = right;
  return id;
}

ConeKernel::ConeKernel(const RaycastScene& scene, std::vector<float> centers,
                       std::vector<float> normals, const ConeKernelOptions& options,
                       double metres_per_unit)
    : scene_(scene),
      centers_(std::move(centers)),
      normals_(std::move(normals)),
      options_(options),
      reuse_local_(static_cast<float>(std::max(0.0, options.visibility_reuse_m) /
                                      std::max(1e-12, metres_per_unit))),
      tree_(centers_) {
  if (centers_.size() != normals_.size() ||
      static_cast<int64_t>(centers_.size()) != 3 * static_cast<int64_t>(scene.num_faces())) {
    throw InvalidInputError(
        "cone kernel: centres and normals must be #F x 3 for the scene's faces");
  }
  if (!(options_.sigma_deg > 0) || !(options_.cutoff_sigmas > 0)) {
    throw InvalidInputError("--sigma and --cutoff must be > 0");
  }
  if (options_.sigma_deg * options_.cutoff_sigmas >= 89.0) {
    throw InvalidInputError(
        "--sigma times --cutoff must be below 89 degrees (a cone, not a hemisphere)");
  }
  if (options_.type == KernelType::kRays && options_.rays_per_sample < 1) {
    throw InvalidInputError("--rays-per-sample must be >= 1");
  }
}

int64_t ConeKernel::accumulate(const Eigen::Vector3f& eye, const Eigen::Vector3f& dir_in, double dt,
                               double* out, ConeScratch& s, uint64_t sample_id) const {
  const float pi = static_cast<float>(std::acos(-1.0));
  const float sigma = static_cast<float>(options_.sigma_deg) * pi / 180.f;
  const float cutoff = sigma * static_cast<float>(options_.cutoff_sigmas);
  const Eigen::Vector3f dir = dir_in.normalized();
  const float inv2s2 = 1.f / (2.f * sigma * sigma);

  if (options_.type == KernelType::kRays) {
    // Orthonormal frame around dir, Gaussian angular offsets truncated at the cutoff.
    const Eigen::Vector3f a =
        std::abs(dir.x()) < 0.9f ? Eigen::Vector3f::UnitX() : Eigen::Vector3f::UnitY();
    const Eigen::Vector3f t1 = dir.cross(a).normalized();
    const Eigen::Vector3f t2 = dir.cross(t1);
    std::mt19937_64 rng(options_.seed * 0x9E3779B97F4A7C15ull + sample_id);
    std::normal_distribution<float> gauss(0.f, sigma);
    const int n = options_.rays_per_sample;
    const double w = dt / n;
    int64_t touched = 0;
    for (int k = 0; k < n; ++k) {
      float x, y;
      do {
        x = gauss(rng);
        y = gauss(rng);
      } while (x * x + y * y > cutoff * cutoff);
      const float th = std::sqrt(x * x + y * y);
      const Eigen::Vector3f off = th > 0 ? ((x / th) * t1 + (y / th) * t2).eval() : t1;
      Ray r;
      r.origin = eye;
      r.dir = std::cos(th) * dir + std::sin(th) * off;
      const Hit h = scene_.intersect(r);
      if (h.face != kNone && h.front) {
        out[h.face] += w;
        ++touched;
      }
    }
    return touched;
  }

  s.faces.clear();
  s.weights.clear();
  s.rays.clear();
  s.ray_slot.clear();
  const bool reuse = options_.occlusion && reuse_local_ > 0.f;
  if (reuse) {
    const size_t nf = centers_.size() / 3;
    if (s.stamp.size() != nf) {
      s.stamp.assign(nf, 0);
      s.visible.assign(nf, 0);
      s.generation = 0;
    }
    if (!((eye - s.cache_eye).norm() <= reuse_local_)) {
      if (++s.generation == 0) {  // wrapped: clear the stamps
        std::fill(s.stamp.begin(), s.stamp.end(), 0);
        s.generation = 1;
      }
      s.cache_eye = eye;
    }
  }
  tree_.query_cone(eye, dir, cutoff, [&](int32_t f) {
    const Eigen::Vector3f c = Eigen::Map<const Eigen::Vector3f>(centers_.data() + 3 * f);
    const Eigen::Vector3f nrm = Eigen::Map<const Eigen::Vector3f>(normals_.data() + 3 * f);
    const Eigen::Vector3f to_c = c - eye;
    if (!(nrm.dot(to_c) < 0.f)) return;  // back-facing or edge-on
    if (reuse && s.stamp[f] == s.generation && !s.visible[f]) return;
    // theta^2 from t = tan(theta) = |c x d| / (c . d): atan(t)^2 = t^2 (1 - 2 t^2 / 3 + 23 t^4 /
    // 45) to O(t^8) (1e-11 relative at the 3 deg cut-off), exact where acos of a float cosine loses
    // precision, and no transcendental call but the exp.
    const float along = to_c.dot(dir);
    const float t2 = to_c.cross(dir).squaredNorm() / (along * along);
    const float th2 = t2 * (1.f - t2 * (2.f / 3.f - t2 * (23.f / 45.f)));
    s.faces.push_back(f);
    s.weights.push_back(std::exp(-th2 * inv2s2));
    if (options_.occlusion && !(reuse && s.stamp[f] == s.generation)) {
      Ray r;
      r.origin = eye;
      r.dir = to_c;
      r.tnear = 0.f;
      r.tfar = 1.f - 1e-4f;  // stop just short of the centre: the face itself does not block
      s.rays.push_back(r);
      s.ray_slot.push_back(static_cast<int32_t>(s.faces.size()) - 1);
    }
  });
  const int64_t k = static_cast<int64_t>(s.faces.size());
  const int64_t nr = static_cast<int64_t>(s.rays.size());
  s.blocked.assign(k, 0);
  if (nr > 0) {
    std::vector<uint8_t>& occ = s.occluded;
    occ.resize(nr);
    scene_.occluded_packets(s.rays.data(), nr, occ.data(), true);
    s.rays_cast += nr;
    for (int64_t j = 0; j < nr; ++j) {
      const int32_t slot = s.ray_slot[j];
      s.blocked[slot] = occ[j];
      if (reuse) {
        const int32_t f = s.faces[slot];
        s.stamp[f] = s.generation;
        s.visible[f] = occ[j] ? 0 : 1;
      }
    }
  }
  int64_t touched = 0;
  for (int64_t i = 0; i < k; ++i) {
    if (s.blocked[i]) continue;
    out[s.faces[i]] += dt * s.weights[i];
    ++touched;
  }
  return touched;
}

}  // namespace texsal
