#include "texsal/mesh/geometry.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "texsal/mesh/error.h"

namespace texsal {

Normalization network_normalization(const std::vector<float>& positions) {
  Normalization n;
  const size_t nv = positions.size() / 3;
  if (nv == 0) return n;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (size_t v = 0; v < nv; ++v) {
    const Eigen::Vector3d p(positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]);
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  n.center = 0.5 * (lo + hi);
  double r2 = 0.0;
  for (size_t v = 0; v < nv; ++v) {
    const Eigen::Vector3d p(positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]);
    r2 = std::max(r2, (p - n.center).squaredNorm());
  }
  const double r = std::sqrt(r2);
  n.scale = (r > 0.0 && std::isfinite(r)) ? 1.0 / r : 1.0;
  return n;
}

std::vector<float> apply_normalization(const std::vector<float>& positions,
                                       const Normalization& n) {
  std::vector<float> out(positions.size());
  for (size_t i = 0; i + 2 < positions.size(); i += 3) {
    for (int a = 0; a < 3; ++a) {
      out[i + a] = static_cast<float>((positions[i + a] - n.center[a]) * n.scale);
    }
  }
  return out;
}

FaceGeometry compute_face_geometry(const std::vector<float>& positions,
                                   const std::vector<int32_t>& faces) {
  const size_t nv = positions.size() / 3;
  const size_t nf = faces.size() / 3;
  FaceGeometry g;
  g.centers.resize(3 * nf);
  g.corners.resize(9 * nf);
  g.normals.resize(3 * nf);
  g.areas.resize(nf);
  for (size_t f = 0; f < nf; ++f) {
    Eigen::Vector3d p[3];
    for (int c = 0; c < 3; ++c) {
      const int32_t v = faces[3 * f + c];
      if (v < 0 || static_cast<size_t>(v) >= nv) {
        throw InvalidInputError("face " + std::to_string(f) + " references vertex " +
                                std::to_string(v) + " but there are " + std::to_string(nv) +
                                " vertices (0-based)");
      }
      p[c] = Eigen::Vector3d(positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]);
    }
    const Eigen::Vector3d center = (p[0] + p[1] + p[2]) / 3.0;
    const Eigen::Vector3d cross = (p[1] - p[0]).cross(p[2] - p[0]);
    const double len = cross.norm();
    const Eigen::Vector3d normal = cross / std::max(len, 1e-6);
    for (int a = 0; a < 3; ++a) {
      g.centers[3 * f + a] = static_cast<float>(center[a]);
      g.normals[3 * f + a] = static_cast<float>(normal[a]);
      for (int c = 0; c < 3; ++c)
        g.corners[9 * f + 3 * c + a] = static_cast<float>(p[c][a] - center[a]);
    }
    g.areas[f] = static_cast<float>(0.5 * len);
  }
  return g;
}

}  // namespace texsal
