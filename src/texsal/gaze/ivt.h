// Velocity-threshold fixation filter (Tobii Pro I-VT, Olsen 2012) with docs/design.md's defaults.
//
// Steps, in order: gap fill (invalid runs spanning <= gap_fill_max_s are interpolated), velocity
// (the angle between the world-space gaze directions at the two ends of a window of
// velocity_window_s centred on the sample, divided by the time between them; the window always
// reaches at least one sample either side, so at 120 Hz it spans samples i-1..i+1), classification
// (fixation below the threshold), grouping of consecutive fixation samples, merge of adjacent
// fixations, discard of short ones.
//
// Time convention: sample i stands for the interval between the midpoints to its neighbours (half
// the adjacent interval at the ends of the log), so a fixation of N samples at a steady rate f
// lasts N / f, and the sample weights dt of the cone kernel sum to the fixation durations.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace texsal {

struct IvtOptions {
  double velocity_window_s = 0.020;        ///< --velocity-window
  double velocity_threshold_deg_s = 30.0;  ///< --velocity-threshold
  double gap_fill_max_s = 0.075;           ///< --gap-fill; 0 disables
  double merge_max_gap_s = 0.075;          ///< --merge-gap; negative disables merging
  double merge_max_angle_deg = 0.5;        ///< --merge-angle
  double min_fixation_s = 0.060;           ///< --min-fixation; 0 keeps every fixation
};

enum class SampleClass : uint8_t {
  kInvalid = 0,  ///< no data (after gap fill)
  kFixation = 1,
  kSaccade = 2,  ///< velocity at or above the threshold
  kUnknown = 3,  ///< valid, but the window reaches invalid data: no velocity
};

struct IvtFixation {
  int64_t first = 0, last = 0;  ///< sample range, inclusive
  double start_s = 0, end_s = 0;
  double duration_s() const { return end_s - start_s; }
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  ///< mean world gaze direction, unit
};

struct IvtResult {
  std::vector<SampleClass> classes;    ///< per sample
  std::vector<uint8_t> gap_filled;     ///< per sample, 1 where gap fill made it valid
  std::vector<double> velocity_deg_s;  ///< per sample, NaN where undefined
  std::vector<double> sample_dt;       ///< per sample, seconds (see the time convention)
  std::vector<IvtFixation> fixations;  ///< after merge and discard, in time order
  int64_t num_gap_filled = 0;
  int64_t num_merged = 0;     ///< merges performed
  int64_t num_discarded = 0;  ///< fixations dropped as too short
};

/// `time_s` strictly increasing, `dirs` world-space gaze directions (any length > 0 where valid),
/// `valid` 0/1; all the same length. O(n).
IvtResult classify_ivt(const std::vector<double>& time_s, const std::vector<Eigen::Vector3d>& dirs,
                       const std::vector<uint8_t>& valid, const IvtOptions& options = {});

/// Angle between two directions in radians, robust near 0 and pi.
double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

}  // namespace texsal
