// Helpers for the gaze tests: log text builders and a direction from angles.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <string>

namespace texsal::test {

/// Unit direction rotated from -z by yaw (about +y) and pitch (about +x), degrees.
inline Eigen::Vector3d dir_deg(double yaw, double pitch = 0.0) {
  const double d = std::acos(-1.0) / 180.0;
  return Eigen::Vector3d(-std::sin(yaw * d) * std::cos(pitch * d), std::sin(pitch * d),
                         -std::cos(yaw * d) * std::cos(pitch * d));
}

inline std::string log_header() {
  return "time_s,gaze_origin_x,gaze_origin_y,gaze_origin_z,gaze_dir_x,gaze_dir_y,gaze_dir_z,"
         "head_pos_x,head_pos_y,head_pos_z,head_dir_x,head_dir_y,head_dir_z,valid\n";
}

inline std::string log_row(double t, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                           int valid) {
  char buf[400];
  std::snprintf(buf, sizeof(buf), "%.6f,%.6f,%.6f,%.6f,%.7f,%.7f,%.7f,%.6f,%.6f,%.6f,0,0,-1,%d\n",
                t, o.x(), o.y(), o.z(), d.x(), d.y(), d.z(), o.x(), o.y(), o.z(), valid);
  return buf;
}

}  // namespace texsal::test
