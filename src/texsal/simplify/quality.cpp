#include "texsal/simplify/quality.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>

#include "texsal/mesh/error.h"
#include "texsal/simplify/bvh.h"
#include "texsal/texture/sampling.h"
#include "texsal/util/parallel.h"

namespace texsal {

namespace {

struct Sample {
  Eigen::Vector3d p;
  int32_t face;
  Eigen::Vector3d bary;
  bool vertex = false;  ///< a mesh vertex (on every face around it), not an area sample
};

Eigen::Vector3d pos(const TexturedMesh& m, int32_t f, int c) {
  return m.position(m.faces[3 * f + c]).cast<double>();
}

// Face f's normal times twice its area (the side it faces, by its winding).
Eigen::Vector3d area_normal(const TexturedMesh& m, int32_t f) {
  return (pos(m, f, 1) - pos(m, f, 0)).cross(pos(m, f, 2) - pos(m, f, 0));
}

// Every vertex (as a sample of one of its faces) plus `n` area-uniform samples.
std::vector<Sample> sample_surface(const TexturedMesh& m, int64_t n, uint64_t seed) {
  const int32_t nf = m.num_faces();
  std::vector<double> cdf(nf);
  double total = 0;
  for (int32_t f = 0; f < nf; ++f) {
    total += 0.5 * area_normal(m, f).norm();
    cdf[f] = total;
  }
  std::vector<Sample> out;
  out.reserve(static_cast<size_t>(n) + m.num_vertices());
  std::vector<uint8_t> seen(m.num_vertices(), 0);
  for (int32_t f = 0; f < nf; ++f)
    for (int c = 0; c < 3; ++c) {
      const int32_t v = m.faces[3 * f + c];
      if (seen[v]) continue;
      seen[v] = 1;
      Eigen::Vector3d b = Eigen::Vector3d::Zero();
      b[c] = 1;
      out.push_back({pos(m, f, c), f, b, true});
    }
  if (!(total > 0)) return out;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (int64_t i = 0; i < n; ++i) {
    const double x = u01(rng) * total;
    const int32_t f = static_cast<int32_t>(
        std::min<ptrdiff_t>(std::lower_bound(cdf.begin(), cdf.end(), x) - cdf.begin(), nf - 1));
    const double r1 = std::sqrt(u01(rng)), r2 = u01(rng);
    const Eigen::Vector3d b(1 - r1, r1 * (1 - r2), r1 * r2);
    out.push_back({b[0] * pos(m, f, 0) + b[1] * pos(m, f, 1) + b[2] * pos(m, f, 2), f, b});
  }
  return out;
}

Eigen::Vector3f color_at(const TexturedMesh& m, int32_t f, const Eigen::Vector3d& b) {
  const Material* mat = m.face_material(f);
  if (mat == nullptr) return Eigen::Vector3f::Ones();
  Eigen::Vector2f uv = Eigen::Vector2f::Zero();
  for (int c = 0; c < 3; ++c) uv += static_cast<float>(b[c]) * m.corner_uv(f, c);
  return sample_material(m, *mat, uv, Filter::kBilinear).head<3>();
}

// Runs fn(i) for i in [0, n) on the hardware threads (at most 8).
template <typename Fn>
void parallel_for(int64_t n, Fn fn) {
  parallel_chunks(n, std::min(8, resolve_threads(0)), 256, [&](int64_t b, int64_t e, int) {
    for (int64_t i = b; i < e; ++i) fn(i);
  });
}

}  // namespace

QualityReport measure_quality(const TexturedMesh& input, const TexturedMesh& output,
                              const std::vector<float>& input_saliency,
                              const QualityOptions& options) {
  if (input.num_faces() == 0 || output.num_faces() == 0) {
    throw InvalidInputError("quality report: both meshes need faces (input has " +
                            std::to_string(input.num_faces()) + ", output " +
                            std::to_string(output.num_faces()) + ")");
  }
  const bool weighted = !input_saliency.empty();
  if (weighted && static_cast<int64_t>(input_saliency.size()) != input.num_faces()) {
    throw InvalidInputError("quality report: " + std::to_string(input_saliency.size()) +
                            " saliency values but the input has " +
                            std::to_string(input.num_faces()) + " faces");
  }
  std::vector<float> sal;
  if (weighted) {
    float smax = 0.f;
    for (float s : input_saliency) smax = std::max(smax, s);
    sal.resize(input_saliency.size());
    for (size_t f = 0; f < sal.size(); ++f)
      sal[f] = smax > 0.f ? std::max(0.f, input_saliency[f]) / smax : 1.f;
  }
  QualityReport rep;
  const auto box = bounding_box(input);
  rep.diagonal = (box.second - box.first).norm();
  const double diag = rep.diagonal > 0 ? rep.diagonal : 1.0;
  const TriangleBvh in_bvh(input.positions, input.faces);
  const TriangleBvh out_bvh(output.positions, output.faces);
  const std::vector<Sample> fwd = sample_surface(input, options.samples, options.seed);
  const std::vector<Sample> bwd = sample_surface(output, options.samples, options.seed + 1);
  rep.forward_samples = static_cast<int64_t>(fwd.size());
  rep.backward_samples = static_cast<int64_t>(bwd.size());
  // Per sample: distance, weight, colour error (forward only).
  std::vector<double> dist_f(fwd.size()), dist_b(bwd.size()), w_f(fwd.size(), 1.0),
      w_b(bwd.size(), 1.0), col(fwd.size(), 0.0);
  parallel_for(static_cast<int64_t>(fwd.size()), [&](int64_t i) {
    const Sample& s = fwd[i];
    const ClosestPoint cp = out_bvh.closest(s.p);
    dist_f[i] = std::sqrt(cp.distance_squared);
    if (weighted) w_f[i] = sal[s.face];
    if (options.color && !s.vertex) {
      // The same surface's colour: the closest point facing the sample's side (else any). The
      // closest point is it when its face faces that side (the common case: one query).
      const Eigen::Vector3d n = area_normal(input, s.face);
      ClosestPoint cc =
          area_normal(output, cp.face).dot(n) > 0.0 ? cp : out_bvh.closest_facing(s.p, n);
      if (cc.face < 0) cc = cp;
      col[i] = (color_at(input, s.face, s.bary) - color_at(output, cc.face, cc.barycentric))
                   .cast<double>()
                   .squaredNorm();
    }
  });
  parallel_for(static_cast<int64_t>(bwd.size()), [&](int64_t i) {
    const ClosestPoint cp = in_bvh.closest(bwd[i].p);
    dist_b[i] = std::sqrt(cp.distance_squared);
    if (weighted) w_b[i] = sal[cp.face];
  });
  double sum2 = 0, wsum2 = 0, wsum = 0, csum = 0;
  int64_t ncol = 0;
  for (size_t i = 0; i < fwd.size(); ++i) {
    ncol += fwd[i].vertex ? 0 : 1;
    rep.forward_hausdorff = std::max(rep.forward_hausdorff, dist_f[i]);
    sum2 += dist_f[i] * dist_f[i];
    wsum2 += w_f[i] * dist_f[i] * dist_f[i];
    wsum += w_f[i];
    rep.weighted_hausdorff = std::max(rep.weighted_hausdorff, w_f[i] * dist_f[i]);
    csum += col[i];
  }
  for (size_t i = 0; i < bwd.size(); ++i) {
    rep.backward_hausdorff = std::max(rep.backward_hausdorff, dist_b[i]);
    sum2 += dist_b[i] * dist_b[i];
    wsum2 += w_b[i] * dist_b[i] * dist_b[i];
    wsum += w_b[i];
    rep.weighted_hausdorff = std::max(rep.weighted_hausdorff, w_b[i] * dist_b[i]);
  }
  rep.forward_hausdorff /= diag;
  rep.backward_hausdorff /= diag;
  rep.hausdorff = std::max(rep.forward_hausdorff, rep.backward_hausdorff);
  rep.rms = std::sqrt(sum2 / static_cast<double>(fwd.size() + bwd.size())) / diag;
  if (weighted) {
    rep.weighted_rms = wsum > 0 ? std::sqrt(wsum2 / wsum) / diag : 0.0;
    rep.weighted_hausdorff /= diag;
  } else {
    rep.weighted_hausdorff = 0.0;
  }
  rep.color_rms =
      options.color && ncol > 0 ? std::sqrt(csum / (3.0 * static_cast<double>(ncol))) : 0.0;
  return rep;
}

}  // namespace texsal
