// I-VT on synthetic velocity profiles at 120 Hz (the Vive Pro Eye's rate).
#include "texsal/gaze/ivt.h"

#include <gtest/gtest.h>

#include <functional>

#include "gaze_test_util.h"

namespace texsal {
namespace {

constexpr double kRate = 120.0;

struct Profile {
  std::vector<double> t;
  std::vector<Eigen::Vector3d> d;
  std::vector<uint8_t> valid;
};

// n samples; yaw(i) in degrees and valid(i).
Profile make(
    int n, const std::function<double(int)>& yaw,
    const std::function<bool(int)>& valid = [](int) { return true; },
    const std::function<double(int)>& pitch = [](int) { return 0.0; }) {
  Profile p;
  for (int i = 0; i < n; ++i) {
    p.t.push_back(i / kRate);
    p.d.push_back(test::dir_deg(yaw(i), pitch(i)));
    p.valid.push_back(valid(i) ? 1 : 0);
  }
  return p;
}

// 0 deg for samples 0..35, a 10 deg saccade over samples 36..40 (200 deg/s), 10 deg from 41 on.
double saccade_yaw(int i) {
  return i <= 35 ? 0.0 : i >= 41 ? 10.0 : 10.0 * (i - 35) / 6.0;
}

TEST(Ivt, SaccadeBetweenTwoFixationsGivesExactlyTwoFixations) {
  const Profile p = make(77, saccade_yaw);
  const IvtResult r = classify_ivt(p.t, p.d, p.valid);
  ASSERT_EQ(r.fixations.size(), 2u);
  // The window spans i-1..i+1, so sample 35 (next to the first moving sample) and 41 (next to the
  // last) are saccade samples: fixations are samples 0..34 and 42..76, 35 samples = 35/120 s each.
  EXPECT_EQ(r.fixations[0].first, 0);
  EXPECT_EQ(r.fixations[0].last, 34);
  EXPECT_EQ(r.fixations[1].first, 42);
  EXPECT_EQ(r.fixations[1].last, 76);
  EXPECT_NEAR(r.fixations[0].duration_s(), 35 / kRate, 1e-9);
  EXPECT_NEAR(r.fixations[1].duration_s(), 35 / kRate, 1e-9);
  EXPECT_NEAR(r.fixations[1].start_s, 41.5 / kRate, 1e-9);
  for (int i = 35; i <= 41; ++i) EXPECT_EQ(r.classes[i], SampleClass::kSaccade) << i;
  EXPECT_NEAR(r.velocity_deg_s[38], 10.0 / 6.0 * kRate, 1e-6);        // 200 deg/s mid-saccade
  EXPECT_NEAR(r.velocity_deg_s[35], 10.0 / 6.0 * kRate / 2.0, 1e-6);  // 100 deg/s at its edge
  EXPECT_NEAR(r.velocity_deg_s[10], 0.0, 1e-6);
  EXPECT_NEAR(test::dir_deg(10).dot(r.fixations[1].direction), 1.0, 1e-9);
  EXPECT_EQ(r.num_discarded, 0);
}

TEST(Ivt, ThresholdFlagDecidesWhatIsASaccade) {
  const Profile p = make(77, saccade_yaw);
  IvtOptions opt;
  opt.velocity_threshold_deg_s = 250.0;  // above the saccade's 200 deg/s
  opt.merge_max_gap_s = -1;
  const IvtResult r = classify_ivt(p.t, p.d, p.valid, opt);
  ASSERT_EQ(r.fixations.size(), 1u);
  EXPECT_NEAR(r.fixations[0].duration_s(), 77 / kRate, 1e-9);
}

TEST(Ivt, GapFillBridgesShortDataLossButNotBlinks) {
  // 5 invalid samples: the bracketing valid samples are 6/120 = 50 ms apart (<= 75 ms).
  const Profile short_gap = make(
      60, [](int) { return 0.0; }, [](int i) { return i < 20 || i > 24; });
  const IvtResult a = classify_ivt(short_gap.t, short_gap.d, short_gap.valid);
  EXPECT_EQ(a.num_gap_filled, 5);
  ASSERT_EQ(a.fixations.size(), 1u);
  EXPECT_NEAR(a.fixations[0].duration_s(), 60 / kRate, 1e-9);
  // 20 invalid samples (175 ms, a blink): not filled, the fixation is split in two.
  const Profile blink = make(
      80, [](int) { return 0.0; }, [](int i) { return i < 30 || i > 49; });
  IvtOptions no_merge;
  no_merge.merge_max_gap_s = -1;
  const IvtResult b = classify_ivt(blink.t, blink.d, blink.valid, no_merge);
  EXPECT_EQ(b.num_gap_filled, 0);
  ASSERT_EQ(b.fixations.size(), 2u);
  EXPECT_EQ(b.classes[40], SampleClass::kInvalid);
  // Samples 29 and 50 have an invalid neighbour in their window: no velocity.
  EXPECT_EQ(b.classes[29], SampleClass::kUnknown);
  EXPECT_EQ(b.fixations[0].last, 28);
  EXPECT_EQ(b.fixations[1].first, 51);
  // With gap fill up to 0.2 s, the blink is bridged.
  IvtOptions wide;
  wide.gap_fill_max_s = 0.2;
  EXPECT_EQ(classify_ivt(blink.t, blink.d, blink.valid, wide).fixations.size(), 1u);
}

TEST(Ivt, AdjacentFixationsCloseInTimeAndAngleAreMerged) {
  // Fixation at 0 deg, a 2-sample glitch 2 deg up, then a fixation at 0.2 deg yaw.
  auto yaw = [](int i) { return i < 40 ? 0.0 : 0.2; };
  auto pitch = [](int i) { return i == 40 || i == 41 ? 2.0 : 0.0; };
  const Profile p = make(
      80, yaw, [](int) { return true; }, pitch);
  const IvtResult merged = classify_ivt(p.t, p.d, p.valid);
  ASSERT_EQ(merged.fixations.size(), 1u);
  EXPECT_EQ(merged.num_merged, 1);
  EXPECT_NEAR(merged.fixations[0].duration_s(), 80 / kRate, 1e-9);
  IvtOptions off;
  off.merge_max_gap_s = -1;
  EXPECT_EQ(classify_ivt(p.t, p.d, p.valid, off).fixations.size(), 2u);
  IvtOptions narrow;
  narrow.merge_max_angle_deg = 0.1;  // the two fixations are 0.2 deg apart
  EXPECT_EQ(classify_ivt(p.t, p.d, p.valid, narrow).fixations.size(), 2u);
}

TEST(Ivt, ShortFixationsAreDiscarded) {
  // Fixation, saccade, a 7-sample (58 ms) pause, saccade, fixation.
  auto yaw = [](int i) {
    if (i <= 30) return 0.0;
    if (i <= 35) return 2.0 * (i - 30);  // to 10 deg
    if (i <= 43) return 10.0;            // samples 35..43 still; 36..42 are fixation samples
    if (i <= 48) return 10.0 + 2.0 * (i - 43);
    return 20.0;
  };
  const Profile p = make(90, yaw);
  const IvtResult r = classify_ivt(p.t, p.d, p.valid);
  EXPECT_EQ(r.num_discarded, 1);
  ASSERT_EQ(r.fixations.size(), 2u);
  IvtOptions keep;
  keep.min_fixation_s = 0;
  const IvtResult k = classify_ivt(p.t, p.d, p.valid, keep);
  ASSERT_EQ(k.fixations.size(), 3u);
  EXPECT_EQ(k.fixations[1].first, 36);
  EXPECT_NEAR(k.fixations[1].duration_s(), 7 / kRate, 1e-9);
}

TEST(Ivt, SampleDurationsSumToTheLog) {
  const Profile p = make(50, [](int) { return 0.0; });
  const IvtResult r = classify_ivt(p.t, p.d, p.valid);
  double sum = 0;
  for (double x : r.sample_dt) sum += x;
  EXPECT_NEAR(sum, 50 / kRate, 1e-9);
}

}  // namespace
}  // namespace texsal
