// The paper's statistics (Zhang et al., AAAI 2025, "Analysis"): are salient faces more curved and
// more textured than non-salient ones?
//
// Protocol, per mesh and per q in {10, 20, 30} %: "salient" = the top q % of faces by ground truth
// (round(q F / 100), at least 1; ties broken by face index), "non-salient" = the rest. 100
// repetitions of 1000 random (salient, non-salient) pairs, drawn uniformly with replacement with a
// seeded RNG; each repetition gives P(X_salient > X_nonsalient) (strict, as the paper; ties are
// reported separately). Reported: the mean over repetitions with a percentile bootstrap
// confidence interval of that mean (resampling repetitions), and a Mann-Whitney U test of the full
// salient vs non-salient samples (normal approximation with tie correction, two-sided p; its
// effect size U / (n1 n2) = P(X_s > X_n) + P(X_s = X_n) / 2 over all pairs).
// Pooled over meshes: the mean of the per-mesh means with a bootstrap interval over meshes (one
// mesh: its own interval), and a
// Mann-Whitney U test of the union of all meshes' salient and non-salient faces.
//
// Features (per face): |Gaussian curvature| (mesh/curvature.h) computed on the mesh normalised as
// the network does (farthest vertex at radius 1), so that values pool across meshes; and the
// texture colour variance over the 9x9 UV grid (texture/uv_grid.h face_color_variance, the
// paper's definition).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "texsal/mesh/textured_mesh.h"

namespace texsal {

struct StatisticsOptions {
  std::vector<double> salient_percents{10, 20, 30};
  int repetitions = 100;
  int pairs = 1000;
  int bootstrap = 1000;      ///< bootstrap resamples for the intervals
  double confidence = 0.95;  ///< interval level
  uint64_t seed = 0;
};

struct MannWhitney {
  double u = 0;        ///< U of the salient sample: #(s > n) + #(s == n) / 2
  double auc = 0.5;    ///< U / (n1 n2)
  double z = 0;        ///< standardised U (continuity and tie corrected); 0 when undefined
  double p_value = 1;  ///< two-sided, normal approximation
  int64_t n_salient = 0, n_nonsalient = 0;
};

struct PairComparison {
  double percent = 0;    ///< q
  double p_greater = 0;  ///< mean over repetitions of P(X_s > X_n)
  double ci_low = 0, ci_high = 0;
  double p_tie = 0;  ///< mean over repetitions of P(X_s == X_n)
  MannWhitney mann_whitney;
};

/// One feature on one mesh: one entry per salient percent. `gt` and `feature` are #F.
/// Throws InvalidInputError for mismatched sizes, non-finite values, fewer than 2 faces or a
/// percent outside (0, 100). Deterministic for a given options.seed.
std::vector<PairComparison> compare_salient_nonsalient(const std::vector<float>& gt,
                                                       const std::vector<float>& feature,
                                                       const StatisticsOptions& options = {});

/// Mann-Whitney U of sample a against sample b.
MannWhitney mann_whitney_u(const std::vector<double>& a, const std::vector<double>& b);

struct MeshStatistics {
  std::string name;
  int32_t faces = 0;
  bool textured = false;  ///< some face has a texture image (otherwise variance is all 0)
  std::vector<PairComparison> curvature;  ///< |Gaussian curvature|
  std::vector<PairComparison> variance;   ///< texture colour variance
  /// Kept for pooling: the features and the salient masks per percent.
  std::vector<float> abs_gaussian, color_variance;
  std::vector<std::vector<char>> salient;
};

/// Both features of one mesh. `gt` must have #F values. The per-mesh seed is options.seed.
MeshStatistics analyze_mesh(const TexturedMesh& mesh, const std::vector<float>& gt,
                            const std::string& name, const StatisticsOptions& options = {});

struct PooledStatistics {
  int32_t meshes = 0;
  std::vector<PairComparison> curvature, variance;
};

/// Pooling of several meshes (see the header comment).
PooledStatistics pool_statistics(const std::vector<MeshStatistics>& meshes,
                                 const StatisticsOptions& options = {});

/// The top-q % mask of `gt` (round(q F / 100) faces, at least 1 and at most F - 1).
std::vector<char> salient_mask(const std::vector<float>& gt, double percent);

}  // namespace texsal
