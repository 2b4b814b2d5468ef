#include "texsal/saliency/statistics.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "texsal/mesh/curvature.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/geometry.h"
#include "texsal/mesh/topology.h"
#include "texsal/texture/uv_grid.h"

namespace texsal {

namespace {

void check_values(const std::vector<float>& v, const char* what) {
  for (size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) {
      throw InvalidInputError(std::string("statistics: ") + what + " value at face " +
                              std::to_string(i) + " is not finite");
    }
  }
}

std::pair<double, double> bootstrap_mean_ci(const std::vector<double>& x, int resamples,
                                            double confidence, std::mt19937_64& rng) {
  if (x.empty()) return {0, 0};
  if (x.size() == 1 || resamples < 1) {
    const double m = std::accumulate(x.begin(), x.end(), 0.0) / static_cast<double>(x.size());
    return {m, m};
  }
  std::uniform_int_distribution<size_t> pick(0, x.size() - 1);
  std::vector<double> means(resamples);
  for (int r = 0; r < resamples; ++r) {
    double s = 0;
    for (size_t k = 0; k < x.size(); ++k) s += x[pick(rng)];
    means[r] = s / static_cast<double>(x.size());
  }
  std::sort(means.begin(), means.end());
  const double alpha = (1.0 - confidence) / 2.0;
  auto at = [&](double q) {
    const double pos = q * (resamples - 1);
    const size_t lo = static_cast<size_t>(std::floor(pos));
    const size_t hi = std::min(lo + 1, means.size() - 1);
    return means[lo] + (pos - static_cast<double>(lo)) * (means[hi] - means[lo]);
  };
  return {at(alpha), at(1.0 - alpha)};
}

void check_options(const StatisticsOptions& o) {
  for (double q : o.salient_percents) {
    if (!(q > 0 && q < 100)) {
      throw InvalidInputError("statistics: salient percent " + std::to_string(q) +
                              " must be in (0, 100)");
    }
  }
  if (o.repetitions < 1 || o.pairs < 1 || o.bootstrap < 0 ||
      !(o.confidence > 0 && o.confidence < 1)) {
    throw InvalidInputError(
        "statistics: repetitions and pairs must be >= 1, bootstrap >= 0, confidence in (0,1)");
  }
}

}  // namespace

std::vector<char> salient_mask(const std::vector<float>& gt, double percent) {
  const size_t n = gt.size();
  std::vector<char> mask(n, 0);
  if (n < 2) return mask;
  long k = std::lround(percent * static_cast<double>(n) / 100.0);
  k = std::max(1L, std::min(static_cast<long>(n) - 1, k));
  std::vector<int32_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int32_t a, int32_t b) { return gt[a] > gt[b]; });
  for (long i = 0; i < k; ++i) mask[order[i]] = 1;
  return mask;
}

MannWhitney mann_whitney_u(const std::vector<double>& a, const std::vector<double>& b) {
  MannWhitney r;
  r.n_salient = static_cast<int64_t>(a.size());
  r.n_nonsalient = static_cast<int64_t>(b.size());
  if (a.empty() || b.empty()) return r;
  std::vector<std::pair<double, int>> all;
  all.reserve(a.size() + b.size());
  for (double x : a) all.push_back({x, 0});
  for (double x : b) all.push_back({x, 1});
  std::sort(all.begin(), all.end());
  const double n = static_cast<double>(all.size());
  const double n1 = static_cast<double>(a.size()), n2 = static_cast<double>(b.size());
  double rank_sum = 0, tie_term = 0;
  for (size_t i = 0; i < all.size();) {
    size_t j = i;
    while (j < all.size() && all[j].first == all[i].first) ++j;
    const double t = static_cast<double>(j - i);
    const double mid = (static_cast<double>(i) + static_cast<double>(j) + 1) / 2.0;  // 1-based
    for (size_t k = i; k < j; ++k)
      if (all[k].second == 0) rank_sum += mid;
    tie_term += t * t * t - t;
    i = j;
  }
  r.u = rank_sum - n1 * (n1 + 1) / 2.0;
  r.auc = r.u / (n1 * n2);
  const double mean = n1 * n2 / 2.0;
  const double var = n1 * n2 / 12.0 * ((n + 1) - tie_term / (n * (n - 1)));
  if (var > 0) {
    const double d = r.u - mean;
    const double cc = d > 0 ? -0.5 : (d < 0 ? 0.5 : 0.0);
    r.z = (d + cc) / std::sqrt(var);
    r.p_value = std::erfc(std::fabs(r.z) / std::sqrt(2.0));
  }
  return r;
}

std::vector<PairComparison> compare_salient_nonsalient(const std::vector<float>& gt,
                                                       const std::vector<float>& feature,
                                                       const StatisticsOptions& options) {
  check_options(options);
  if (gt.size() != feature.size()) {
    throw InvalidInputError("statistics: " + std::to_string(gt.size()) +
                            " ground-truth values but " + std::to_string(feature.size()) +
                            " feature values; both need one per face");
  }
  if (gt.size() < 2) throw InvalidInputError("statistics: need at least 2 faces");
  check_values(gt, "ground truth");
  check_values(feature, "feature");
  std::vector<PairComparison> out;
  std::mt19937_64 rng(options.seed);
  for (double q : options.salient_percents) {
    const std::vector<char> mask = salient_mask(gt, q);
    std::vector<double> sal, non;
    for (size_t i = 0; i < gt.size(); ++i) (mask[i] ? sal : non).push_back(feature[i]);
    PairComparison c;
    c.percent = q;
    std::uniform_int_distribution<size_t> ps(0, sal.size() - 1), pn(0, non.size() - 1);
    std::vector<double> reps(options.repetitions);
    double ties = 0;
    for (int r = 0; r < options.repetitions; ++r) {
      int greater = 0, equal = 0;
      for (int k = 0; k < options.pairs; ++k) {
        const double a = sal[ps(rng)], b = non[pn(rng)];
        greater += a > b;
        equal += a == b;
      }
      reps[r] = static_cast<double>(greater) / options.pairs;
      ties += static_cast<double>(equal) / options.pairs;
    }
    c.p_greater = std::accumulate(reps.begin(), reps.end(), 0.0) / options.repetitions;
    c.p_tie = ties / options.repetitions;
    std::tie(c.ci_low, c.ci_high) =
        bootstrap_mean_ci(reps, options.bootstrap, options.confidence, rng);
    c.mann_whitney = mann_whitney_u(sal, non);
    out.push_back(c);
  }
  return out;
}

MeshStatistics analyze_mesh(const TexturedMesh& mesh, const std::vector<float>& gt,
                            const std::string& name, const StatisticsOptions& options) {
  if (gt.size() != static_cast<size_t>(mesh.num_faces())) {
    throw InvalidInputError(name + ": " + std::to_string(gt.size()) +
                            " ground-truth values but the mesh has " +
                            std::to_string(mesh.num_faces()) +
                            " faces; the CSV must have one line per face in the mesh's face order");
  }
  MeshStatistics s;
  s.name = name;
  s.faces = mesh.num_faces();
  TexturedMesh normalized = mesh;
  normalized.positions = apply_normalization(mesh.positions, network_normalization(mesh.positions));
  const Topology topo = build_topology(normalized);
  const Curvature k = compute_curvature(normalized, topo);
  s.abs_gaussian.resize(k.face_gaussian.size());
  for (size_t f = 0; f < s.abs_gaussian.size(); ++f)
    s.abs_gaussian[f] = std::fabs(k.face_gaussian[f]);
  s.color_variance = face_color_variance(mesh);
  for (int32_t f = 0; f < mesh.num_faces() && !s.textured; ++f) {
    const Image* img = mesh.face_image(f);
    s.textured = img && !img->empty();
  }
  s.curvature = compare_salient_nonsalient(gt, s.abs_gaussian, options);
  StatisticsOptions second = options;
  second.seed = options.seed + 1;
  s.variance = compare_salient_nonsalient(gt, s.color_variance, second);
  for (double q : options.salient_percents) s.salient.push_back(salient_mask(gt, q));
  return s;
}

PooledStatistics pool_statistics(const std::vector<MeshStatistics>& meshes,
                                 const StatisticsOptions& options) {
  check_options(options);
  PooledStatistics p;
  p.meshes = static_cast<int32_t>(meshes.size());
  if (meshes.empty()) return p;
  std::mt19937_64 rng(options.seed + 7);
  for (int feature = 0; feature < 2; ++feature) {
    std::vector<PairComparison>& out = feature == 0 ? p.curvature : p.variance;
    for (size_t qi = 0; qi < options.salient_percents.size(); ++qi) {
      PairComparison c;
      c.percent = options.salient_percents[qi];
      std::vector<double> per_mesh, sal, non;
      double ties = 0;
      for (const MeshStatistics& m : meshes) {
        const std::vector<PairComparison>& v = feature == 0 ? m.curvature : m.variance;
        per_mesh.push_back(v[qi].p_greater);
        ties += v[qi].p_tie;
        const std::vector<float>& x = feature == 0 ? m.abs_gaussian : m.color_variance;
        for (size_t f = 0; f < x.size(); ++f) (m.salient[qi][f] ? sal : non).push_back(x[f]);
      }
      c.p_greater = std::accumulate(per_mesh.begin(), per_mesh.end(), 0.0) /
                    static_cast<double>(per_mesh.size());
      c.p_tie = ties / static_cast<double>(meshes.size());
      std::tie(c.ci_low, c.ci_high) =
          bootstrap_mean_ci(per_mesh, options.bootstrap, options.confidence, rng);
      if (meshes.size() == 1) {  // nothing to resample across meshes: the mesh's own interval
        const PairComparison& only = (feature == 0 ? meshes[0].curvature : meshes[0].variance)[qi];
        c.ci_low = only.ci_low;
        c.ci_high = only.ci_high;
      }
      c.mann_whitney = mann_whitney_u(sal, non);
      out.push_back(c);
    }
  }
  return p;
}

}  // namespace texsal
