// Saliency metrics for one mesh (docs/reference-network.md section 5), with the published
// code's pitfalls handled: where the formula is 0/0 or an empty mean (a constant map, no
// fixations) the result is a documented value with `defined = false` and a warning, never NaN.
//
// pred, gt: #F per-face maps (the mesh's face order). areas: optional #F face areas; when given,
// every face counts with its area (the "area-weighted" variants), otherwise each face counts 1.
// fixations: #F, a face is fixated where the value is > 0 (the published FixationMap CSVs).
// Non-finite values or mismatched sizes throw InvalidInputError; so do negative values where a
// metric treats a map as a distribution (SIM, KLD).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace texsal {

struct MetricValue {
  double value = 0;
  /// false: the formula was undefined here and `value` is the fallback named in `warning`.
  bool defined = true;
  std::string warning;
};

/// Pearson correlation. Constant pred or gt: 0 (undefined).
MetricValue metric_cc(const std::vector<float>& pred, const std::vector<float>& gt,
                      const std::vector<float>& areas = {});

/// Similarity (histogram intersection) after min-max normalising each map and scaling it to sum 1
/// (with areas: a_i x_i / sum a x). A constant map is taken as uniform (a_i / sum a), undefined;
/// two constant maps give 1.
MetricValue metric_sim(const std::vector<float>& pred, const std::vector<float>& gt,
                       const std::vector<float>& areas = {});

/// KL divergence of gt from pred, sum g' log(eps + g' / (p' + eps)), p' = p / sum p (with areas:
/// a p / sum a p), eps = 2.220446049250313e-16 (the published value), computed in double.
/// A map summing to 0 is taken as uniform (undefined).
MetricValue metric_kld(const std::vector<float>& pred, const std::vector<float>& gt,
                       const std::vector<float>& areas = {});

/// Squared error: mean (p - g)^2 (with areas: sum a (p-g)^2 / sum a). The published "SE" is this
/// over all test faces of all test meshes, i.e. the face-count-weighted mean of the per-mesh
/// values. Empty: 0 (undefined).
MetricValue metric_se(const std::vector<float>& pred, const std::vector<float>& gt,
                      const std::vector<float>& areas = {});

/// Normalised scanpath saliency: z = (p - mean p) / std p (unbiased, N - 1; with areas the
/// weighted mean and the weighted variance sum a (p - m)^2 / sum a scaled by N/(N-1)), averaged
/// over fixated faces (area-weighted with areas). Constant pred: 0; no fixations: 0 (undefined).
MetricValue metric_nss(const std::vector<float>& pred, const std::vector<float>& fixations,
                       const std::vector<float>& areas = {});

struct AucOptions {
  uint64_t seed = 0;   ///< RNG seed (jitter of AUC-Judd, random faces of AUC-Borji)
  bool jitter = true;  ///< AUC-Judd: add U(0,1) / 1e7 to break ties (as published)
  int splits = 100;    ///< AUC-Borji
  double step = 0.1;   ///< AUC-Borji threshold step
  /// AUC-Judd: reproduce the published Python off-by-one (tp[i+1] = i / N_fix) instead of the
  /// MATLAB reference (tp[i+1] = (i + 1) / N_fix, the default).
  bool python_off_by_one = false;
};

/// AUC-Judd: thresholds at the fixated faces' values; tp = fraction of fixations above, fp =
/// fraction of non-fixated faces above (with areas: fractions of fixated / non-fixated area).
/// No fixations or no non-fixated face: 0.5 (undefined). Constant pred (jitter off): 0.5
/// (undefined).
MetricValue metric_auc_judd(const std::vector<float>& pred, const std::vector<float>& fixations,
                            const AucOptions& options = {}, const std::vector<float>& areas = {});

/// AUC-Borji: `splits` times, N_fix faces drawn uniformly with replacement (with areas: with
/// probability proportional to area) as negatives; thresholds 0, step, ... over the min-max
/// normalised map; the mean AUC. Seeded: deterministic. Fewer than 2 fixated faces (the published
/// sum(gt) <= 1 test) or a constant pred: 0.5 (undefined).
MetricValue metric_auc_borji(const std::vector<float>& pred, const std::vector<float>& fixations,
                             const AucOptions& options = {}, const std::vector<float>& areas = {});

/// All of the above for one mesh. fixations empty: NSS and the AUCs are left undefined (0.5 / 0)
/// with a warning "no fixation map".
struct MetricReport {
  MetricValue cc, sim, kld, se, nss, auc_judd, auc_borji;
  /// The warnings of every undefined metric, "<metric>: <warning>".
  std::vector<std::string> warnings() const;
};
MetricReport compute_metrics(const std::vector<float>& pred, const std::vector<float>& gt,
                             const std::vector<float>& fixations = {},
                             const std::vector<float>& areas = {}, const AucOptions& options = {});

}  // namespace texsal
