// Metric values against hand-computed numbers, including the degenerate cases of
// docs/reference-network.md section 5 (constant maps, empty fixations): a defined value and a flag.
#include "texsal/saliency/metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "texsal/mesh/error.h"

namespace texsal {
namespace {

TEST(Metrics, CcHandComputed) {
  // Deviations (-1.5,-.5,.5,1.5) and (-1.5,.5,-.5,1.5): cov 4, variances 5 and 5.
  const MetricValue v = metric_cc({1, 2, 3, 4}, {1, 3, 2, 4});
  EXPECT_TRUE(v.defined);
  EXPECT_NEAR(v.value, 0.8, 1e-12);
  // Area-weighted: weights (2,1,1), weighted means 0.75, cov 1.75, variances 2.75.
  EXPECT_NEAR(metric_cc({0, 1, 2}, {0, 2, 1}, {2, 1, 1}).value, 1.75 / 2.75, 1e-9);
  EXPECT_NEAR(metric_cc({0, 1, 2}, {2, 1, 0}).value, -1.0, 1e-12);
}

TEST(Metrics, CcConstantMapIsZeroAndFlagged) {
  const MetricValue v = metric_cc({0.5f, 0.5f, 0.5f}, {0, 1, 2});
  EXPECT_FALSE(v.defined);
  EXPECT_EQ(v.value, 0.0);
  EXPECT_NE(v.warning.find("prediction is constant"), std::string::npos);
  EXPECT_FALSE(std::isnan(metric_cc({1, 1}, {1, 1}).value));
}

TEST(Metrics, SimHandComputed) {
  // p: min-max (0,1/3,1) -> (0,.25,.75); g: (0,0,1). SIM = 0.75.
  const MetricValue v = metric_sim({0, 1, 3}, {2, 2, 4});
  EXPECT_TRUE(v.defined);
  EXPECT_NEAR(v.value, 0.75, 1e-12);
  // Constant prediction: uniform (1/3 each), SIM = 1/3, flagged.
  const MetricValue c = metric_sim({1, 1, 1}, {0, 0, 1});
  EXPECT_FALSE(c.defined);
  EXPECT_NEAR(c.value, 1.0 / 3.0, 1e-12);
  // Two constant maps: both uniform, identical, 1.
  EXPECT_NEAR(metric_sim({2, 2}, {5, 5}).value, 1.0, 1e-12);
  // Areas: p -> (0, 1) weighted (1, 3) -> (0, 1); g = (1, 0) -> (1, 0). SIM = 0.
  EXPECT_NEAR(metric_sim({0, 1}, {1, 0}, {1, 3}).value, 0.0, 1e-12);
}

TEST(Metrics, KldHandComputed) {
  // p' = (.5,.5), g' = (.25,.75): .25 ln .5 + .75 ln 1.5.
  const MetricValue v = metric_kld({1, 1}, {1, 3});
  EXPECT_TRUE(v.defined);
  EXPECT_NEAR(v.value, 0.25 * std::log(0.5) + 0.75 * std::log(1.5), 1e-12);
  EXPECT_NEAR(metric_kld({2, 6}, {1, 3}).value, 0.0, 1e-12);
  // A zero in the prediction: large but finite (the published eps = 2.22e-16 in double).
  const double eps = 2.220446049250313e-16;
  const MetricValue z = metric_kld({0, 1}, {1, 1});
  EXPECT_NEAR(z.value, 0.5 * std::log(eps + 0.5 / eps) + 0.5 * std::log(eps + 0.5 / (1 + eps)),
              1e-9);
  EXPECT_GT(z.value, 17.0);
  // Ground truth summing to 0: taken as uniform, flagged, finite.
  const MetricValue u = metric_kld({1, 3}, {0, 0});
  EXPECT_FALSE(u.defined);
  EXPECT_NEAR(u.value, 0.5 * std::log(0.5 / 0.25) + 0.5 * std::log(0.5 / 0.75), 1e-12);
  // Area-weighted: p = (1,1) weights (1,3) -> (.25,.75) equals g = (1,1) weighted -> 0.
  EXPECT_NEAR(metric_kld({1, 1}, {1, 1}, {1, 3}).value, 0.0, 1e-12);
  EXPECT_THROW(metric_kld({-1, 1}, {1, 1}), InvalidInputError);
}

TEST(Metrics, SeHandComputed) {
  EXPECT_NEAR(metric_se({1, 2}, {0, 4}).value, 2.5, 1e-12);
  EXPECT_NEAR(metric_se({1, 2}, {0, 4}, {3, 1}).value, 1.75, 1e-12);
  EXPECT_FALSE(metric_se({}, {}).defined);
  EXPECT_THROW(metric_se({1, 2}, {1}), InvalidInputError);
}

TEST(Metrics, NssHandComputed) {
  // mean 1.5, unbiased std sqrt(5/3); the fixated face has z = 1.5 / sqrt(5/3).
  const MetricValue v = metric_nss({0, 1, 2, 3}, {0, 0, 0, 1});
  EXPECT_TRUE(v.defined);
  EXPECT_NEAR(v.value, 1.5 / std::sqrt(5.0 / 3.0), 1e-12);
  const MetricValue none = metric_nss({0, 1, 2, 3}, {0, 0, 0, 0});
  EXPECT_FALSE(none.defined);
  EXPECT_EQ(none.value, 0.0);
  EXPECT_NE(none.warning.find("no fixated face"), std::string::npos);
  const MetricValue flat = metric_nss({2, 2, 2}, {1, 0, 0});
  EXPECT_FALSE(flat.defined);
  EXPECT_EQ(flat.value, 0.0);
}

TEST(Metrics, AucJuddHandComputed) {
  AucOptions o;
  o.jitter = false;
  // Thresholds 0.8, 0.4: (fp, tp) = (0, .5), (.5, 1) then (1, 1): area 0.875.
  const std::vector<float> s{0.1f, 0.4f, 0.5f, 0.8f}, fix{0, 1, 0, 1};
  EXPECT_NEAR(metric_auc_judd(s, fix, o).value, 0.875, 1e-12);
  // The published Python's off-by-one: (.5, 0), (1, .5), (1, 1): area 0.125.
  o.python_off_by_one = true;
  EXPECT_NEAR(metric_auc_judd(s, fix, o).value, 0.125, 1e-12);
  o.python_off_by_one = false;
  // Unit areas equal the unweighted value; jitter (seeded) changes it by < 1e-6 here.
  EXPECT_NEAR(metric_auc_judd(s, fix, o, {1, 1, 1, 1}).value, 0.875, 1e-12);
  EXPECT_NEAR(metric_auc_judd(s, fix).value, 0.875, 1e-6);
  // Area-weighted: the non-fixated face 0.5 has area 3 of 4 non-fixated units: fp = .75.
  EXPECT_NEAR(metric_auc_judd(s, fix, o, {1, 1, 3, 1}).value, 0.75 * (0.5 + 1) / 2 + 0.25 * 1.0,
              1e-12);
}

TEST(Metrics, AucDegenerateCasesAreHalfAndFlagged) {
  const std::vector<float> s{0.1f, 0.4f, 0.5f};
  for (const MetricValue& v :
       {metric_auc_judd(s, {0, 0, 0}), metric_auc_judd(s, {1, 1, 1}),
        metric_auc_borji(s, {0, 1, 0}), metric_auc_borji({1, 1, 1}, {1, 1, 0})}) {
    EXPECT_FALSE(v.defined);
    EXPECT_EQ(v.value, 0.5);
    EXPECT_FALSE(v.warning.empty());
  }
  AucOptions o;
  o.jitter = false;
  EXPECT_FALSE(metric_auc_judd({1, 1, 1}, {1, 0, 0}, o).defined);
}

TEST(Metrics, AucBorjiIsSeededAndSeparatesGoodFromBadMaps) {
  const int n = 1000;
  std::vector<float> fix(n, 0), good(n, 0), bad(n, 1), random(n);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0, 1);
  for (int i = 0; i < n; ++i) random[i] = u(rng);
  for (int i = 0; i < n; i += 100) {
    fix[i] = 1;
    good[i] = 1;
    bad[i] = 0;
  }
  AucOptions o;
  o.seed = 42;
  const MetricValue g = metric_auc_borji(good, fix, o);
  EXPECT_TRUE(g.defined);
  EXPECT_GT(g.value, 0.97);  // only random faces that happen to be fixated count as negatives
  EXPECT_LT(metric_auc_borji(bad, fix, o).value, 0.1);
  EXPECT_NEAR(metric_auc_borji(random, fix, o).value, 0.5, 0.15);
  EXPECT_EQ(metric_auc_borji(random, fix, o).value, metric_auc_borji(random, fix, o).value);
  o.seed = 43;
  EXPECT_NE(metric_auc_borji(random, fix, o).value,
            metric_auc_borji(random, fix, AucOptions{}).value);
}

TEST(Metrics, ReportCollectsWarnings) {
  const MetricReport r = compute_metrics({0, 1, 2}, {0, 2, 1});
  EXPECT_NEAR(r.cc.value, 0.5, 1e-12);
  const std::vector<std::string> w = r.warnings();
  ASSERT_EQ(w.size(), 3u);  // NSS and both AUCs: no fixation map
  EXPECT_EQ(w[0].rfind("NSS: no fixation map", 0), 0u) << w[0];
  EXPECT_THROW(compute_metrics({0, NAN}, {0, 1}), InvalidInputError);
}

}  // namespace
}  // namespace texsal
