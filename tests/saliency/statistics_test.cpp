// The paper's statistics on constructed cases with known answers.
#include "texsal/saliency/statistics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "support/test_helpers.h"
#include "texsal/mesh/error.h"

namespace texsal {
namespace {

TEST(Statistics, MannWhitneyHandComputed) {
  // All three salient values above both others: U = 6, AUC 1; var = 3*2/12*(6) = 3,
  // z = (6 - 3 - 0.5) / sqrt(3) = 1.4434, two-sided p = 0.1489.
  const MannWhitney r = mann_whitney_u({3, 4, 5}, {1, 2});
  EXPECT_DOUBLE_EQ(r.u, 6.0);
  EXPECT_DOUBLE_EQ(r.auc, 1.0);
  EXPECT_NEAR(r.z, 2.5 / std::sqrt(3.0), 1e-12);
  EXPECT_NEAR(r.p_value, 0.14891467, 1e-6);
  // Ties count one half: U = 1 (3 > 1) + 0.5 (2 == 2) + 0 + ... for {2, 3} vs {1, 2}: 2 + 1.5.
  EXPECT_DOUBLE_EQ(mann_whitney_u({2, 3}, {1, 2}).u, 3.5);
  // All equal: U = n1 n2 / 2, zero variance: z = 0, p = 1.
  const MannWhitney t = mann_whitney_u({1, 1}, {1, 1});
  EXPECT_DOUBLE_EQ(t.auc, 0.5);
  EXPECT_EQ(t.z, 0.0);
  EXPECT_EQ(t.p_value, 1.0);
}

TEST(Statistics, SalientMaskTakesTheTopPercent) {
  const std::vector<float> gt{0.1f, 0.9f, 0.5f, 0.7f, 0.2f, 0.3f, 0.0f, 0.8f, 0.6f, 0.4f};
  const std::vector<char> m = salient_mask(gt, 30);
  EXPECT_EQ(m, (std::vector<char>{0, 1, 0, 1, 0, 0, 0, 1, 0, 0}));
  const std::vector<char> one = salient_mask(gt, 1);  // round(0.1) = 0, at least 1
  EXPECT_EQ(std::count(one.begin(), one.end(), 1), 1);
  EXPECT_EQ(one[1], 1);
}

TEST(Statistics, FeatureEqualToGroundTruthGivesCertainty) {
  std::vector<float> gt(500);
  for (size_t i = 0; i < gt.size(); ++i) gt[i] = static_cast<float>((i * 37) % 500);
  const std::vector<PairComparison> c = compare_salient_nonsalient(gt, gt);
  ASSERT_EQ(c.size(), 3u);
  for (const PairComparison& x : c) {
    EXPECT_DOUBLE_EQ(x.p_greater, 1.0);
    EXPECT_DOUBLE_EQ(x.ci_low, 1.0);
    EXPECT_DOUBLE_EQ(x.ci_high, 1.0);
    EXPECT_DOUBLE_EQ(x.p_tie, 0.0);
    EXPECT_DOUBLE_EQ(x.mann_whitney.auc, 1.0);
    EXPECT_LT(x.mann_whitney.p_value, 1e-20);
  }
  EXPECT_EQ(c[1].percent, 20.0);
  EXPECT_EQ(c[1].mann_whitney.n_salient, 100);
}

TEST(Statistics, KnownProbabilityOfFiftyFivePercent) {
  // Salient faces (top 10 % by gt) have features d + 0.5, the others d, d uniform on 0..9:
  // P(a + 0.5 > b) = P(a >= b) = 55 / 100 exactly for the full samples.
  const int n = 1000;
  std::vector<float> gt(n), feature(n);
  for (int i = 0; i < n; ++i) {
    gt[i] = static_cast<float>(n - i);
    feature[i] = static_cast<float>(i % 10) + (i < 100 ? 0.5f : 0.f);
  }
  StatisticsOptions o;
  o.salient_percents = {10};
  const std::vector<PairComparison> c = compare_salient_nonsalient(gt, feature, o);
  ASSERT_EQ(c.size(), 1u);
  // 100 x 1000 pairs: standard error sqrt(.55 .45 / 1e5) = 0.0016.
  EXPECT_NEAR(c[0].p_greater, 0.55, 0.008);
  EXPECT_LT(c[0].ci_low, c[0].p_greater);
  EXPECT_GT(c[0].ci_high, c[0].p_greater);
  EXPECT_LT(c[0].ci_high - c[0].ci_low, 0.01);
  EXPECT_LT(c[0].ci_low, 0.555);
  EXPECT_GT(c[0].ci_high, 0.545);
  EXPECT_DOUBLE_EQ(c[0].mann_whitney.auc, 0.55);
  EXPECT_DOUBLE_EQ(c[0].p_tie, 0.0);
  // Deterministic for a seed.
  EXPECT_EQ(compare_salient_nonsalient(gt, feature, o)[0].p_greater, c[0].p_greater);
}

TEST(Statistics, UntexturedMeshHasOnlyTiesInColourVariance) {
  // The cube has no texture: colour variance is 0 on every face, so P(>) = 0 with ties 1 and the
  // Mann-Whitney effect size is exactly one half.
  const TexturedMesh m = test::cube();
  std::vector<float> gt(12);
  for (int f = 0; f < 12; ++f) gt[f] = static_cast<float>(f);
  const MeshStatistics s = analyze_mesh(m, gt, "cube");
  EXPECT_FALSE(s.textured);
  ASSERT_EQ(s.variance.size(), 3u);
  EXPECT_DOUBLE_EQ(s.variance[0].p_greater, 0.0);
  EXPECT_DOUBLE_EQ(s.variance[0].p_tie, 1.0);
  EXPECT_DOUBLE_EQ(s.variance[0].mann_whitney.auc, 0.5);
  // Pooling two copies: the pooled mean equals the per-mesh value.
  const PooledStatistics p = pool_statistics({s, s});
  EXPECT_EQ(p.meshes, 2);
  EXPECT_DOUBLE_EQ(p.curvature[2].p_greater, s.curvature[2].p_greater);
  EXPECT_EQ(p.curvature[2].mann_whitney.n_salient, 2 * s.curvature[2].mann_whitney.n_salient);
}

TEST(Statistics, BadInputThrows) {
  EXPECT_THROW(compare_salient_nonsalient({1, 2, 3}, {1, 2}), InvalidInputError);
  StatisticsOptions o;
  o.salient_percents = {0};
  EXPECT_THROW(compare_salient_nonsalient({1, 2, 3}, {1, 2, 3}, o), InvalidInputError);
  try {
    analyze_mesh(test::cube(), std::vector<float>(5, 0.f), "cube.csv");
    FAIL();
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("the mesh has 12 faces"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace texsal
