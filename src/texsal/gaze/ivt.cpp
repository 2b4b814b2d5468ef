#include "texsal/gaze/ivt.h"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

#include "texsal/mesh/error.h"

namespace texsal {

double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

IvtResult classify_ivt(const std::vector<double>& time_s, const std::vector<Eigen::Vector3d>& dirs,
                       const std::vector<uint8_t>& valid_in, const IvtOptions& opt) {
  const int64_t n = static_cast<int64_t>(time_s.size());
  if (static_cast<int64_t>(dirs.size()) != n || static_cast<int64_t>(valid_in.size()) != n) {
    throw InvalidInputError("classify_ivt: time, direction and validity arrays differ in length");
  }
  IvtResult r;
  r.classes.assign(n, SampleClass::kInvalid);
  r.gap_filled.assign(n, 0);
  r.velocity_deg_s.assign(n, std::numeric_limits<double>::quiet_NaN());
  r.sample_dt.assign(n, 0.0);
  if (n == 0) return r;
  const double pi = std::acos(-1.0);

  // Sample intervals (midpoints to the neighbours).
  std::vector<double> lo(n), hi(n);
  for (int64_t i = 0; i < n; ++i) {
    const double prev = i > 0 ? 0.5 * (time_s[i] - time_s[i - 1]) : -1;
    const double next = i + 1 < n ? 0.5 * (time_s[i + 1] - time_s[i]) : -1;
    const double pv = prev >= 0 ? prev : (next >= 0 ? next : 0.0);
    const double nx = next >= 0 ? next : pv;
    lo[i] = time_s[i] - pv;
    hi[i] = time_s[i] + nx;
    r.sample_dt[i] = hi[i] - lo[i];
  }

  // Gap fill: runs of invalid samples bounded by valid ones, spanning <= gap_fill_max_s.
  std::vector<uint8_t> valid(valid_in);
  std::vector<Eigen::Vector3d> d(n);
  for (int64_t i = 0; i < n; ++i)
    if (valid[i]) d[i] = dirs[i].normalized();
  if (opt.gap_fill_max_s > 0) {
    int64_t i = 0;
    while (i < n) {
      if (valid[i]) {
        ++i;
        continue;
      }
      int64_t j = i;
      while (j < n && !valid[j]) ++j;
      if (i > 0 && j < n && time_s[j] - time_s[i - 1] <= opt.gap_fill_max_s + 1e-9) {
        for (int64_t k = i; k < j; ++k) {
          const double a = (time_s[k] - time_s[i - 1]) / (time_s[j] - time_s[i - 1]);
          d[k] = ((1 - a) * d[i - 1] + a * d[j]).normalized();
          valid[k] = 1;
          r.gap_filled[k] = 1;
          ++r.num_gap_filled;
        }
      }
      i = j;
    }
  }

  // Velocity over the window and classification.
  const double half = 0.5 * opt.velocity_window_s + 1e-9;
  int64_t a = 0, b = 0;
  for (int64_t i = 0; i < n; ++i) {
    if (!valid[i]) continue;
    while (time_s[i] - time_s[a] > half) ++a;
    if (b < i) b = i;
    while (b + 1 < n && time_s[b + 1] - time_s[i] <= half) ++b;
    int64_t j0 = std::min(a, i > 0 ? i - 1 : i);
    int64_t j1 = std::max(b, i + 1 < n ? i + 1 : i);
    if (j0 == j1) {
      r.classes[i] = SampleClass::kUnknown;
      continue;
    }
    if (!valid[j0] || !valid[j1]) {
      r.classes[i] = SampleClass::kUnknown;
      continue;
    }
    const double v = angle_between(d[j0], d[j1]) * 180.0 / pi / (time_s[j1] - time_s[j0]);
    r.velocity_deg_s[i] = v;
    r.classes[i] =
        v < opt.velocity_threshold_deg_s ? SampleClass::kFixation : SampleClass::kSaccade;
  }

  // Group.
  std::vector<IvtFixation> raw;
  for (int64_t i = 0; i < n;) {
    if (r.classes[i] != SampleClass::kFixation) {
      ++i;
      continue;
    }
    int64_t j = i;
    while (j + 1 < n && r.classes[j + 1] == SampleClass::kFixation) ++j;
    IvtFixation f;
    f.first = i;
    f.last = j;
    f.start_s = lo[i];
    f.end_s = hi[j];
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int64_t k = i; k <= j; ++k) sum += d[k];
    f.direction = sum.normalized();
    raw.push_back(f);
    i = j + 1;
  }

  // Merge adjacent fixations that are close in time and direction.
  std::vector<IvtFixation> merged;
  const double merge_rad = opt.merge_max_angle_deg * pi / 180.0;
  for (const IvtFixation& f : raw) {
    if (!merged.empty() && opt.merge_max_gap_s >= 0) {
      IvtFixation& p = merged.back();
      if (f.start_s - p.end_s <= opt.merge_max_gap_s + 1e-9 &&
          angle_between(p.direction, f.direction) <= merge_rad) {
        const double wp = p.duration_s(), wf = f.duration_s();
        p.direction = (wp * p.direction + wf * f.direction).normalized();
        p.last = f.last;
        p.end_s = f.end_s;
        ++r.num_merged;
        continue;
      }
    }
    merged.push_back(f);
  }

  // Discard short fixations.
  for (const IvtFixation& f : merged) {
    if (f.duration_s() + 1e-9 < opt.min_fixation_s) {
      ++r.num_discarded;
      continue;
    }
    r.fixations.push_back(f);
  }
  return r;
}

}  // namespace texsal
