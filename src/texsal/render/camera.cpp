#include "texsal/render/camera.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <string>

#include "texsal/mesh/error.h"

namespace texsal::render {

namespace {
constexpr double kPi = 3.14159265358979323846;
double radians(double deg) {
  return deg * kPi / 180.0;
}
}  // namespace

namespace {

// The camera's screen frame: forward, right and up unit vectors, and the half extents of the image
// plane at distance 1.
struct ScreenFrame {
  Eigen::Vector3d f, r, u;
  double half_w, half_h;
};

ScreenFrame screen_frame(const Camera& c, int width, int height) {
  ScreenFrame s;
  s.f = c.forward();
  s.r = s.f.cross(c.up).normalized();
  s.u = s.r.cross(s.f);
  s.half_h = std::tan(radians(c.fov) / 2);
  s.half_w = s.half_h * width / static_cast<double>(height);
  return s;
}

}  // namespace

Ray Camera::ray(double x, double y, int width, int height) const {
  const ScreenFrame s = screen_frame(*this, width, height);
  const double sx = (2 * x / width - 1) * s.half_w, sy = (1 - 2 * y / height) * s.half_h;
  Ray ray;
  ray.origin = eye.cast<float>();
  ray.dir = (s.f + sx * s.r + sy * s.u).normalized().cast<float>();
  return ray;
}

bool Camera::project(const Eigen::Vector3d& point, int width, int height, double* x,
                     double* y) const {
  const ScreenFrame s = screen_frame(*this, width, height);
  const Eigen::Vector3d d = point - eye;
  const double depth = d.dot(s.f);
  if (!(depth > 0)) return false;
  *x = (d.dot(s.r) / depth / s.half_w + 1) * width / 2;
  *y = (1 - d.dot(s.u) / depth / s.half_h) * height / 2;
  return true;
}

BoundingSphere bounding_sphere(const TexturedMesh& mesh) {
  BoundingSphere s;
  const size_t n = mesh.positions.size() / 3;
  if (n == 0) return s;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p(mesh.positions[3 * i], mesh.positions[3 * i + 1],
                            mesh.positions[3 * i + 2]);
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  s.center = 0.5 * (lo + hi);
  double r2 = 0;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p(mesh.positions[3 * i], mesh.positions[3 * i + 1],
                            mesh.positions[3 * i + 2]);
    r2 = std::max(r2, (p - s.center).squaredNorm());
  }
  s.radius = r2 > 0 ? std::sqrt(r2) : 1;
  return s;
}

Camera orbit_camera(const BoundingSphere& sphere, const OrbitOptions& o, double aspect) {
  if (!(o.fov > 1 && o.fov < 170))
    throw InvalidInputError("--fov " + std::to_string(o.fov) +
                            ": the field of view must lie between 1 and 170 degrees");
  if (o.distance != 0 && !(o.distance >= 1))
    throw InvalidInputError("--distance " + std::to_string(o.distance) +
                            ": the eye would sit inside the mesh's bounding sphere; use at least 1 "
                            "(bounding radii) or 0 to fit the view");
  Camera c;
  c.fov = o.fov;
  c.target = sphere.center;
  const double half_v = radians(o.fov) / 2;
  const double half_h = std::atan(std::tan(half_v) * aspect);
  const double half = std::min(half_v, half_h);
  const double dist = o.distance > 0 ? o.distance : 1.04 / std::sin(half);
  const double az = radians(o.azimuth), el = radians(o.elevation);
  const Eigen::Vector3d dir(std::cos(el) * std::sin(az), std::sin(el), std::cos(el) * std::cos(az));
  c.eye = sphere.center + dist * sphere.radius * dir;
  // Straight up or down: keep the screen's up along -z so the frame stays defined.
  c.up = std::abs(std::sin(el)) > 0.999 ? Eigen::Vector3d(0, 0, el > 0 ? -1 : 1)
                                        : Eigen::Vector3d::UnitY();
  return c;
}

}  // namespace texsal::render
