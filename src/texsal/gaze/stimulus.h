// The stimulus file (docs/formats.md) and the pose of the mesh over time.
//
//   { "mesh": "Apple.obj", "center": [0, 1.3, 0], "radius_m": 0.35,
//     "rotation": { "axis": [0, 1, 0], "deg_per_s": -15.0, "start_deg": 0.0, "start_time_s": 0.0 }
//     }
//
// A point x of the normalised mesh (geometry.h network_normalization: bounding-box centre at the
// origin, farthest vertex at radius 1) is at center + radius_m * R(axis, angle(t)) x at time t,
// angle(t) = start_deg + deg_per_s * (t - start_time_s). "Local frame" below means that normalised
// mesh frame; -15 deg/s about +y is the paper's clockwise turntable.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

namespace texsal {

struct Stimulus {
  std::string mesh;       ///< as written in the file
  std::string mesh_path;  ///< resolved: relative paths are relative to the stimulus file's folder
  Eigen::Vector3d center{0.0, 1.3, 0.0};  ///< metres, world frame
  double radius_m = 0.35;                 ///< the normalised mesh's unit radius in metres
  Eigen::Vector3d axis{0.0, 1.0, 0.0};    ///< unit rotation axis, world frame
  double deg_per_s = -15.0;
  double start_deg = 0.0;
  double start_time_s = 0.0;
  std::string source_path;  ///< the stimulus file, for messages
};

/// Reads and validates. Throws InvalidInputError "<file>: ..." for bad JSON, a missing or
/// mistyped key ("mesh", "center", "radius_m" are required; "rotation" defaults to none), a
/// non-positive radius or a zero axis; IOError when the mesh file does not exist.
Stimulus read_stimulus(const std::string& path);

/// Writes the JSON atomically (mesh as given in s.mesh).
void write_stimulus(const std::string& path, const Stimulus& s);

/// world = center + scale * rotation * local, at one instant.
struct Pose {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double scale = 1.0;
  Eigen::Vector3d to_world(const Eigen::Vector3d& local) const {
    return center + scale * (rotation * local);
  }
  Eigen::Vector3d to_local(const Eigen::Vector3d& world) const {
    return rotation.transpose() * (world - center) / scale;
  }
  /// Directions rotate only; their length is kept.
  Eigen::Vector3d dir_to_local(const Eigen::Vector3d& d) const { return rotation.transpose() * d; }
  Eigen::Vector3d dir_to_world(const Eigen::Vector3d& d) const { return rotation * d; }
};

/// The pose at time t (seconds, the logs' clock).
Pose pose_at(const Stimulus& s, double t);

}  // namespace texsal
