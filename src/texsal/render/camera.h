// A perspective camera orbiting a mesh: azimuth and elevation about its bounding sphere's centre,
// distance in bounding radii, vertical field of view; and the primary ray through a pixel.
#pragma once

#include <Eigen/Core>

#include "texsal/mesh/textured_mesh.h"
#include "texsal/raycast/scene.h"

namespace texsal::render {

struct OrbitOptions {
  double azimuth = 30;    ///< degrees about +y, 0 = looking at the mesh from +z (its front)
  double elevation = 15;  ///< degrees above the horizontal plane
  double distance = 0;    ///< eye distance in bounding radii; 0 = the sphere just fills the view
  double fov = 30;        ///< vertical field of view, degrees
};

/// Pinhole camera: `eye` looking at `target`, `up` the screen's up, `fov` vertical, degrees.
struct Camera {
  Eigen::Vector3d eye = Eigen::Vector3d(0, 0, 3);
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  Eigen::Vector3d up = Eigen::Vector3d::UnitY();
  double fov = 30;

  /// The ray through image point (x, y) of a width x height image (pixel centres at +0.5; y down).
  Ray ray(double x, double y, int width, int height) const;
  /// The inverse of ray(): where `point` lands in a width x height image, in the same pixel
  /// coordinates. False (x, y untouched) for a point at or behind the eye's plane.
  bool project(const Eigen::Vector3d& point, int width, int height, double* x, double* y) const;
  /// Unit view direction (eye towards target).
  Eigen::Vector3d forward() const { return (target - eye).normalized(); }
};

/// The bounding sphere used for framing: the bounding box's centre and the farthest vertex from it.
struct BoundingSphere {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double radius = 1;
};
BoundingSphere bounding_sphere(const TexturedMesh& mesh);

/// The camera of `o` around `sphere`, y up. With distance 0 the eye sits where the sphere fits the
/// smaller of the vertical and horizontal fields of view (`aspect` = width / height) with a 4 %
/// margin. Throws InvalidInputError for fov outside (1, 170) degrees or a distance below 1 that
/// is not 0 (the eye inside the sphere).
Camera orbit_camera(const BoundingSphere& sphere, const OrbitOptions& o, double aspect);

}  // namespace texsal::render
