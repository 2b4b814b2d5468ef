// Gaze logs (docs/formats.md): one CSV per participant and stimulus, header row required,
// columns found by name (any order; extra columns ignored), world frame, metres and seconds.
//
//   time_s, gaze_origin_x, gaze_origin_y, gaze_origin_z, gaze_dir_x, gaze_dir_y, gaze_dir_z,
//   head_pos_x, head_pos_y, head_pos_z, head_dir_x, head_dir_y, head_dir_z, valid
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace texsal {

/// One headset sample, world frame. gaze_dir is normalised on read for valid samples; invalid
/// samples keep whatever the file had (often NaN or zeros) and must not be used.
struct GazeSample {
  double time_s = 0;
  Eigen::Vector3d gaze_origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d gaze_dir = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d head_pos = Eigen::Vector3d::Zero();
  Eigen::Vector3d head_dir = Eigen::Vector3d::UnitZ();
  bool valid = false;
  int64_t line = 0;  ///< 1-based line in the file (0 for generated samples)
};

struct GazeLog {
  std::string path;  ///< for messages
  std::vector<GazeSample> samples;
  int64_t num_valid() const;
};

/// The column names in file order, as written by write_gaze_log.
const std::vector<std::string>& gaze_log_columns();

/// Reads and validates a log. Every problem throws InvalidInputError (IOError if unreadable) naming
/// "<file>:<line>" and the fix: a missing column (line 1), a row with too few fields, a value that
/// is not a number, `valid` not 0/1, a time that is not finite or not strictly after the previous
/// one (unsorted or duplicate timestamps), a valid sample whose gaze origin or direction is
/// non-finite or zero, and a log with no valid sample at all.
GazeLog read_gaze_log(const std::string& path);

/// Writes the 14 columns with a header, atomically. Invalid samples are written as they are.
void write_gaze_log(const std::string& path, const GazeLog& log);

}  // namespace texsal
