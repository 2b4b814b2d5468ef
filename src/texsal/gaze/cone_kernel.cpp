#include "texsal/gaze/cone_kernel.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "texsal/mesh/error.h"

namespace texsal {

namespace {

// Checks the sizes of the kernel's inputs.
void check_sizes(const RaycastScene& scene, size_t centers, size_t normals) {
  if (centers != normals || static_cast<int64_t>(centers) != 3 * int64_t{scene.num_faces()}) {
    throw InvalidInputError(
        "cone kernel: centres and normals must be #F x 3 for the scene's faces");
  }
}

}  // namespace

CentreTree::CentreTree(const std::vector<float>& points, const std::vector<float>& normals,
                       int leaf_size) {
  if (points.size() % 3 != 0 || (!normals.empty() && normals.size() != points.size())) {
    throw InvalidInputError("CentreTree: points and normals must be #P x 3 arrays");
  }
  const int32_t n = static_cast<int32_t>(points.size() / 3);
  order_.resize(n);
  std::iota(order_.begin(), order_.end(), 0);
  if (n == 0) return;
  nodes_.reserve(2 * static_cast<size_t>(n) / std::max(1, leaf_size) + 2);
  build(0, n, std::max(1, leaf_size), points);
  auto gather = [&](const std::vector<float>& src, int c, std::vector<float>& dst) {
    dst.resize(n);
    for (int32_t k = 0; k < n; ++k) dst[k] = src[3 * static_cast<size_t>(order_[k]) + c];
  };
  gather(points, 0, x_);
  gather(points, 1, y_);
  gather(points, 2, z_);
  if (!normals.empty()) {
    gather(normals, 0, nx_);
    gather(normals, 1, ny_);
    gather(normals, 2, nz_);
  }
  // Per node: the cone of (unit, non-zero) normals.
  if (nx_.empty()) return;
  for (Node& nd : nodes_) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int32_t k = nd.begin; k < nd.end; ++k) {
      const Eigen::Vector3d u = normal(k).cast<double>();
      if (u.norm() > 0) sum += u.normalized();
    }
    if (!(sum.norm() > 0)) continue;
    const Eigen::Vector3d axis = sum.normalized();
    double lo = 1.0;
    for (int32_t k = nd.begin; k < nd.end; ++k) {
      const Eigen::Vector3d u = normal(k).cast<double>();
      if (u.norm() > 0) lo = std::min(lo, axis.dot(u.normalized()));
    }
    lo -= 1e-5;  // rounding of the float normals and of the test
    if (lo > 0.0) {
      nd.axis = axis.cast<float>();
      nd.cone_cos = static_cast<float>(lo);
      nd.cone_sin = static_cast<float>(std::sqrt(std::max(0.0, 1.0 - lo * lo)));
    }
  }
}

int32_t CentreTree::build(int32_t begin, int32_t end, int leaf_size,
                          const std::vector<float>& points) {
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f hi = -lo;
  for (int32_t k = begin; k < end; ++k) {
    const Eigen::Vector3f p = Eigen::Map<const Eigen::Vector3f>(points.data() + 3 * order_[k]);
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const int32_t id = static_cast<int32_t>(nodes_.size());
  Node nd;
  nd.center = 0.5f * (lo + hi);
  nd.radius = 0.f;
  for (int32_t k = begin; k < end; ++k) {
    const Eigen::Vector3f p = Eigen::Map<const Eigen::Vector3f>(points.data() + 3 * order_[k]);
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
      [&](int32_t a, int32_t b) { return points[3 * a + axis] < points[3 * b + axis]; });
  const int32_t left = build(begin, mid, leaf_size, points);
  const int32_t right = build(mid, end, leaf_size, points);
  nodes_[id].left = left;
  nodes_[id].right = right;
  return id;
}

void ConeScratch::forget() {
  if (++generation == 0) {  // wrapped: clear the stamps
    std::fill(stamp.begin(), stamp.end(), 0);
    generation = 1;
  }
  cache_eye = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity());
}

ConeKernel::ConeKernel(const RaycastScene& scene, std::vector<float> centers,
                       std::vector<float> normals, const ConeKernelOptions& options,
                       double metres_per_unit)
    : scene_(scene),
      options_(options),
      reuse_local_(static_cast<float>(std::max(0.0, options.visibility_reuse_m) /
                                      std::max(1e-12, metres_per_unit))),
      tree_((check_sizes(scene, centers.size(), normals.size()), centers), normals) {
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

  s.cand.clear();
  s.rays.clear();
  s.ray_slot.clear();
  const bool occlusion = options_.occlusion;
  const bool reuse = occlusion && reuse_local_ > 0.f;
  if (reuse) {
    const size_t nf = static_cast<size_t>(tree_.size());
    if (s.stamp.size() != nf) {
      s.stamp.assign(nf, 0);
      s.visible.assign(nf, 0);
      s.generation = std::max<uint32_t>(1, s.generation);
    }
    if (!((eye - s.cache_eye).norm() <= reuse_local_)) {
      s.forget();
      s.cache_eye = eye;
    }
  }
  tree_.query_front(eye, dir, cutoff, [&](int32_t k, int32_t) { s.cand.push_back(k); });
  const int64_t nc = static_cast<int64_t>(s.cand.size());
  s.candidates += nc;
  s.state.assign(nc, 0);
  if (occlusion) {
    for (int64_t i = 0; i < nc; ++i) {
      const int32_t k = s.cand[i];
      const Eigen::Vector3f to_c = tree_.point(k) - eye;
      if (reuse && s.stamp[k] == s.generation) {
        s.state[i] = s.visible[k] ? 0 : 1;
        continue;
      }
      s.state[i] = 2;
      Ray r;
      r.origin = eye;
      r.dir = to_c;
      r.tnear = 0.f;
      r.tfar = 1.f - 1e-4f;  // stop just short of the centre: the face itself does not block
      s.rays.push_back(r);
      s.ray_slot.push_back(static_cast<int32_t>(i));
    }
  }
  const int64_t nr = static_cast<int64_t>(s.rays.size());
  if (nr > 0) {
    std::vector<uint8_t>& occ = s.occluded;
    occ.resize(nr);
    // Rays from one eye to nearby centres, yet Embree's incoherent mode is faster here (measured
    // 1.5x over the coherent flag on the dataset-sized sphere).
    scene_.occluded_packets(s.rays.data(), nr, occ.data(), false);
    s.rays_cast += nr;
    for (int64_t j = 0; j < nr; ++j) {
      const int32_t i = s.ray_slot[j];
      s.state[i] = occ[j];
      if (reuse) {
        const int32_t k = s.cand[i];
        s.stamp[k] = s.generation;
        s.visible[k] = occ[j] ? 0 : 1;
      }
    }
  }
  int64_t touched = 0;
  for (int64_t i = 0; i < nc; ++i) {
    if (s.state[i] != 0) continue;
    const int32_t k = s.cand[i];
    const Eigen::Vector3f to_c = tree_.point(k) - eye;
    // theta^2 from t = tan(theta) = |c x d| / (c . d): atan(t)^2 = t^2 (1 - 2 t^2 / 3 + 23 t^4 /
    // 45) to O(t^8) (1e-11 relative at the 3 deg cut-off), exact where acos of a float cosine loses
    // precision, and no transcendental call but the exp.
    const float along = to_c.dot(dir);
    const float t2 = to_c.cross(dir).squaredNorm() / (along * along);
    const float th2 = t2 * (1.f - t2 * (2.f / 3.f - t2 * (23.f / 45.f)));
    out[tree_.index(k)] += dt * std::exp(-th2 * inv2s2);
    ++touched;
  }
  return touched;
}

}  // namespace texsal
