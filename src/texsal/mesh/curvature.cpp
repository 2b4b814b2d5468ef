#include "texsal/mesh/curvature.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cassert>
#include <cmath>

namespace texsal {
namespace {
constexpr double kPi = 3.14159265358979323846;
// Faces with 2 * area <= kDegenerate * (longest edge)^2 (angles below ~1e-12 rad) have no reliable
// cotangents; float positions cannot resolve such slivers anyway.
constexpr double kDegenerate = 1e-12;
}  // namespace

Curvature compute_curvature(const TexturedMesh& mesh, const Topology& topology) {
  const WeldResult& weld = topology.weld;
  const int32_t nw = weld.num_welded;
  const size_t nf = weld.faces.size() / 3;
  assert(weld.vertex_map.size() == static_cast<size_t>(mesh.num_vertices()));
  assert(topology.edge_kinds.size() == weld.faces.size());

  std::vector<Eigen::Vector3d> x(nw, Eigen::Vector3d::Zero());
  std::vector<char> placed(nw, 0);
  for (int32_t v = 0; v < mesh.num_vertices(); ++v) {
    const int32_t w = weld.vertex_map[v];
    if (!placed[w]) {
      x[w] = mesh.position(v).cast<double>();
      placed[w] = 1;
    }
  }

  std::vector<double> angle_sum(nw, 0.0), area(nw, 0.0);
  std::vector<Eigen::Vector3d> laplace(nw, Eigen::Vector3d::Zero());
  std::vector<Eigen::Vector3d> normal(nw, Eigen::Vector3d::Zero());
  std::vector<char> on_boundary(nw, 0);

  for (size_t f = 0; f < nf; ++f) {
    const int32_t* id = &weld.faces[3 * f];
    if (id[0] == id[1] || id[1] == id[2] || id[2] == id[0]) continue;  // collapsed
    for (int k = 0; k < 3; ++k) {
      if (topology.edge_kinds[3 * f + k] == EdgeKind::kBoundary) {
        on_boundary[id[k]] = on_boundary[id[(k + 1) % 3]] = 1;
      }
    }
    const Eigen::Vector3d& p0 = x[id[0]];
    const Eigen::Vector3d& p1 = x[id[1]];
    const Eigen::Vector3d& p2 = x[id[2]];
    const Eigen::Vector3d cross = (p1 - p0).cross(p2 - p0);
    const double twice_area = cross.norm();
    const Eigen::Vector3d* p[3] = {&p0, &p1, &p2};
    // Corner k: vertex P = p[k], Q = p[k+1], R = p[k+2]. dot[k] = (Q-P).(R-P); the angle is
    // atan2(|cross|, dot), which is finite even for zero-length edges.
    double dot[3], len2[3];  // len2[k]: squared length of the edge opposite corner k
    double max_len2 = 0.0;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d u = *p[(k + 1) % 3] - *p[k];
      const Eigen::Vector3d v = *p[(k + 2) % 3] - *p[k];
      dot[k] = u.dot(v);
      len2[k] = (*p[(k + 2) % 3] - *p[(k + 1) % 3]).squaredNorm();
      max_len2 = std::max(max_len2, len2[k]);
      angle_sum[id[k]] += std::atan2(twice_area, dot[k]);
    }
    if (!(twice_area > kDegenerate * max_len2)) continue;

    const double a = 0.5 * twice_area;
    double cot[3];
    for (int k = 0; k < 3; ++k) cot[k] = dot[k] / twice_area;
    for (int k = 0; k < 3; ++k) {
      // The edge Q-R opposite corner k gets weight cot[k] at both ends.
      const int32_t q = id[(k + 1) % 3], r = id[(k + 2) % 3];
      const Eigen::Vector3d d = cot[k] * (x[q] - x[r]);
      laplace[q] += d;
      laplace[r] -= d;
      normal[id[k]] += cross;  // |cross| = 2 area: area-weighted
    }
    const int obtuse = dot[0] < 0 ? 0 : dot[1] < 0 ? 1 : dot[2] < 0 ? 2 : -1;
    for (int k = 0; k < 3; ++k) {
      if (obtuse < 0) {
        // Voronoi area at P: (|PR|^2 cot Q + |PQ|^2 cot R) / 8. |PR| is opposite Q, |PQ| opposite
        // R.
        const int q = (k + 1) % 3, r = (k + 2) % 3;
        area[id[k]] += (len2[q] * cot[q] + len2[r] * cot[r]) / 8.0;
      } else {
        area[id[k]] += (k == obtuse) ? a / 2.0 : a / 4.0;
      }
    }
  }

  Curvature out;
  out.vertex_gaussian.assign(nw, 0.f);
  out.vertex_mean.assign(nw, 0.f);
  out.vertex_area.resize(nw);
  for (int32_t w = 0; w < nw; ++w) {
    out.vertex_area[w] = static_cast<float>(area[w]);
    if (!(area[w] > 0.0)) continue;
    const double defect = (on_boundary[w] ? kPi : 2.0 * kPi) - angle_sum[w];
    out.vertex_gaussian[w] = static_cast<float>(defect / area[w]);
    const double n = normal[w].norm();
    if (n > 0.0) {
      // H = 0.5 * K.n, K = laplace / (2 A).
      out.vertex_mean[w] = static_cast<float>(laplace[w].dot(normal[w]) / (n * 4.0 * area[w]));
    }
  }

  out.face_gaussian.resize(nf);
  out.face_mean.resize(nf);
  for (size_t f = 0; f < nf; ++f) {
    const int32_t* id = &weld.faces[3 * f];
    double g = 0.0, h = 0.0;
    for (int c = 0; c < 3; ++c) {
      g += out.vertex_gaussian[id[c]];
      h += out.vertex_mean[id[c]];
    }
    out.face_gaussian[f] = static_cast<float>(g / 3.0);
    out.face_mean[f] = static_cast<float>(h / 3.0);
  }
  return out;
}

}  // namespace texsal
