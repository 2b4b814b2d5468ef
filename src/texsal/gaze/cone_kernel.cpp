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
    dst.assign(static_cast<size_t>(n) + 3, 0.f);  // padded for 4-wide loads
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

void VisibilityTable::clear(size_t slots) {
  if (stamp.size() != slots) {
    stamp.assign(slots, 0);
    visible.assign(slots, 0);
    generation = 0;
  }
  if (++generation == 0) {  // wrapped: clear the stamps
    std::fill(stamp.begin(), stamp.end(), 0);
    generation = 1;
  }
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
  const float pi = static_cast<float>(std::acos(-1.0));
  const float sigma = static_cast<float>(options_.sigma_deg) * pi / 180.f;
  cutoff_ = sigma * static_cast<float>(options_.cutoff_sigmas);
  inv2s2_ = 1.f / (2.f * sigma * sigma);
}

template <typename Visit>
void ConeKernel::query(const Eigen::Vector3f& eye, const Eigen::Vector3f& dir,
                       Visit&& visit) const {
  tree_.query_front_angle(eye, dir, cutoff_,
                          [&](int32_t k, int32_t, float th2) { visit(k, th2 * inv2s2_); });
}

Ray ConeKernel::visibility_ray(const Eigen::Vector3f& eye, int32_t k) const {
  Ray r;
  r.origin = eye;
  r.dir = tree_.point(k) - eye;
  r.tnear = 0.f;
  r.tfar = 1.f - 1e-4f;  // stop just short of the centre: the face itself does not block
  return r;
}

void ConeKernel::test_slots(const Eigen::Vector3f& eye, VisibilityTable& t, ConeScratch& s) const {
  const int64_t n = static_cast<int64_t>(s.slots.size());
  if (n == 0) return;
  s.rays.resize(n);
  for (int64_t j = 0; j < n; ++j) s.rays[j] = visibility_ray(eye, s.slots[j]);
  s.occluded.resize(n);
  // Rays from one eye to nearby centres, yet Embree's incoherent mode is faster here (measured
  // 1.5x over the coherent flag on the dataset-sized sphere).
  scene_.occluded_packets(s.rays.data(), n, s.occluded.data(), false);
  s.rays_cast += n;
  for (int64_t j = 0; j < n; ++j) {
    const int32_t k = s.slots[j];
    t.stamp[k] = t.generation;
    t.visible[k] = s.occluded[j] ? 0 : 1;
  }
}

int64_t ConeKernel::add_weights(double dt, const int32_t* cand, const float* expo, int64_t nc,
                                const uint8_t* blocked, double* out) const {
  int64_t touched = 0;
  for (int64_t i = 0; i < nc; ++i) {
    if (blocked && blocked[i]) continue;
    out[tree_.index(cand[i])] += dt * std::exp(-expo[i]);
    ++touched;
  }
  return touched;
}

int64_t ConeKernel::accumulate(const Eigen::Vector3f& eye, const Eigen::Vector3f& dir_in, double dt,
                               double* out, ConeScratch& s, uint64_t sample_id) const {
  const Eigen::Vector3f dir = dir_in.normalized();
  if (options_.type == KernelType::kRays) {
    // Orthonormal frame around dir, Gaussian angular offsets truncated at the cutoff.
    const float sigma = cutoff_ / static_cast<float>(options_.cutoff_sigmas);
    const float cutoff = cutoff_;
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
  s.expo.clear();
  query(eye, dir, [&](int32_t k, float e) {
    s.cand.push_back(k);
    s.expo.push_back(e);
  });
  const int64_t nc = static_cast<int64_t>(s.cand.size());
  s.candidates += nc;
  if (!options_.occlusion) return add_weights(dt, s.cand.data(), s.expo.data(), nc, nullptr, out);
  s.start.clear(static_cast<size_t>(tree_.size()));
  s.slots.assign(s.cand.begin(), s.cand.end());
  test_slots(eye, s.start, s);
  s.state.resize(nc);
  for (int64_t i = 0; i < nc; ++i) s.state[i] = s.start.visible[s.cand[i]] ? 0 : 1;
  return add_weights(dt, s.cand.data(), s.expo.data(), nc, s.state.data(), out);
}

int64_t ConeKernel::accumulate_fixation(const KernelSample* smp, int64_t n, double* out,
                                        ConeScratch& s) const {
  int64_t touched = 0;
  if (options_.type == KernelType::kRays || !options_.occlusion || !(reuse_local_ > 0.f)) {
    for (int64_t i = 0; i < n; ++i)
      touched += accumulate(smp[i].eye, smp[i].dir, smp[i].dt, out, s, smp[i].id);
    return touched;
  }
  constexpr int64_t kMaxBracket = 64;  // samples; bounds the memory when the eye stands still
  const size_t nf = static_cast<size_t>(tree_.size());
  const float reuse2 = reuse_local_ * reuse_local_;
  s.start.clear(nf);  // tests from the eye of sample a
  int64_t a = 0;
  while (a < n) {
    const Eigen::Vector3f& ea = smp[a].eye;
    int64_t b = a;
    while (b + 1 < n && b + 1 - a <= kMaxBracket && (smp[b + 1].eye - ea).squaredNorm() <= reuse2)
      ++b;
    const int64_t last = b == a ? a : b - 1;  // samples a..last are weighted here
    // Candidates of samples a..last; the union is what must be tested from both ends.
    s.cand.clear();
    s.expo.clear();
    s.cand_begin.assign(1, 0);
    s.slots.clear();
    s.end_slots.clear();
    if (b > a) s.end.clear(nf);
    for (int64_t i = a; i <= last; ++i) {
      const Eigen::Vector3f dir = smp[i].dir.normalized();
      const Eigen::Vector3f& eye = smp[i].eye;
      query(eye, dir, [&](int32_t k, float e) {
        s.cand.push_back(k);
        s.expo.push_back(e);
        if (!s.start.has(k)) {
          s.start.stamp[k] = s.start.generation;  // tested below
          s.slots.push_back(k);
        }
        if (b > a && !s.end.has(k)) {
          s.end.stamp[k] = s.end.generation;
          s.end_slots.push_back(k);
        }
      });
      s.cand_begin.push_back(static_cast<int64_t>(s.cand.size()));
    }
    s.candidates += static_cast<int64_t>(s.cand.size());
    test_slots(ea, s.start, s);
    if (b > a) {
      s.slots.swap(s.end_slots);
      test_slots(smp[b].eye, s.end, s);
    }
    for (int64_t i = a; i <= last; ++i) {
      const int32_t* cand = s.cand.data() + s.cand_begin[i - a];
      const float* expo = s.expo.data() + s.cand_begin[i - a];
      const int64_t nc = s.cand_begin[i - a + 1] - s.cand_begin[i - a];
      const Eigen::Vector3f& eye = smp[i].eye;
      s.state.resize(nc);
      s.rays.clear();
      s.ray_index.clear();
      for (int64_t j = 0; j < nc; ++j) {
        const int32_t k = cand[j];
        const uint8_t vs = s.start.visible[k];
        if (i == a || vs == s.end.visible[k]) {
          s.state[j] = vs ? 0 : 1;
          continue;
        }
        s.rays.push_back(visibility_ray(eye, k));  // the ends disagree: test this sample
        s.ray_index.push_back(static_cast<int32_t>(j));
      }
      const int64_t nr = static_cast<int64_t>(s.rays.size());
      if (nr > 0) {
        s.occluded.resize(nr);
        scene_.occluded_packets(s.rays.data(), nr, s.occluded.data(), false);
        s.rays_cast += nr;
        for (int64_t r = 0; r < nr; ++r) s.state[s.ray_index[r]] = s.occluded[r];
      }
      touched += add_weights(smp[i].dt, cand, expo, nc, s.state.data(), out);
    }
    if (b == a) {
      ++a;
      s.start.clear(nf);
    } else {
      std::swap(s.start, s.end);
      a = b;
    }
  }
  return touched;
}

}  // namespace texsal
