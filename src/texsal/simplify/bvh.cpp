#include "texsal/simplify/bvh.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <limits>

namespace texsal {

ClosestPoint closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  ClosestPoint r;
  auto done = [&](double wa, double wb, double wc) {
    r.barycentric = {wa, wb, wc};
    r.point = wa * a + wb * b + wc * c;
    r.distance_squared = (p - r.point).squaredNorm();
    return r;
  };
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return done(1, 0, 0);
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return done(0, 1, 0);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0 && d1 - d3 > 0) {
    const double v = d1 / (d1 - d3);
    return done(1 - v, v, 0);
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return done(0, 0, 1);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0 && d2 - d6 > 0) {
    const double w = d2 / (d2 - d6);
    return done(1 - w, 0, w);
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0 && (d4 - d3) + (d5 - d6) > 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return done(0, 1 - w, w);
  }
  const double sum = va + vb + vc;
  if (!(std::abs(sum) > 0)) {
    // Degenerate (collinear) triangle: the best of its three edges.
    ClosestPoint best;
    best.distance_squared = std::numeric_limits<double>::infinity();
    const Eigen::Vector3d q[3] = {a, b, c};
    for (int e = 0; e < 3; ++e) {
      const Eigen::Vector3d& x = q[e];
      const Eigen::Vector3d& y = q[(e + 1) % 3];
      const double len2 = (y - x).squaredNorm();
      const double t = len2 > 0 ? std::clamp((p - x).dot(y - x) / len2, 0.0, 1.0) : 0.0;
      const Eigen::Vector3d pt = x + t * (y - x);
      const double d = (p - pt).squaredNorm();
      if (d < best.distance_squared) {
        best.distance_squared = d;
        best.point = pt;
        best.barycentric.setZero();
        best.barycentric[e] = 1 - t;
        best.barycentric[(e + 1) % 3] = t;
      }
    }
    return best;
  }
  const double v = vb / sum, w = vc / sum;
  return done(1 - v - w, v, w);
}

TriangleBvh::TriangleBvh(const std::vector<float>& positions, const std::vector<int32_t>& faces)
    : positions_(positions.begin(), positions.end()), faces_(faces) {
  const int32_t nf = num_faces();
  if (nf == 0) return;
  std::vector<Eigen::Vector3d> centroids(nf);
  for (int32_t f = 0; f < nf; ++f) centroids[f] = (vertex(f, 0) + vertex(f, 1) + vertex(f, 2)) / 3;
  order_.resize(nf);
  for (int32_t f = 0; f < nf; ++f) order_[f] = f;
  nodes_.reserve(2 * static_cast<size_t>(nf) / 3 + 2);
  build(0, nf, centroids);
}

int32_t TriangleBvh::build(int32_t begin, int32_t end,
                           const std::vector<Eigen::Vector3d>& centroids) {
  const int32_t id = static_cast<int32_t>(nodes_.size());
  nodes_.emplace_back();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo, clo = lo, chi = hi;
  for (int32_t i = begin; i < end; ++i) {
    const int32_t f = order_[i];
    for (int c = 0; c < 3; ++c) {
      const Eigen::Vector3d v = vertex(f, c);
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
    clo = clo.cwiseMin(centroids[f]);
    chi = chi.cwiseMax(centroids[f]);
  }
  nodes_[id].lo = lo;
  nodes_[id].hi = hi;
  if (end - begin <= 4) {
    nodes_[id].begin = begin;
    nodes_[id].end = end;
    return id;
  }
  int axis = 0;
  const Eigen::Vector3d ext = chi - clo;
  if (ext[1] > ext[axis]) axis = 1;
  if (ext[2] > ext[axis]) axis = 2;
  const int32_t mid = begin + (end - begin) / 2;
  std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                   [&](int32_t x, int32_t y) { return centroids[x][axis] < centroids[y][axis]; });
  const int32_t left = build(begin, mid, centroids);
  const int32_t right = build(mid, end, centroids);
  nodes_[id].left = left;
  nodes_[id].right = right;
  return id;
}

namespace {
double box_distance_squared(const Eigen::Vector3d& p, const Eigen::Vector3d& lo,
                            const Eigen::Vector3d& hi) {
  const Eigen::Vector3d d = (lo - p).cwiseMax(p - hi).cwiseMax(0.0);
  return d.squaredNorm();
}
}  // namespace

ClosestPoint TriangleBvh::closest(const Eigen::Vector3d& p, const Eigen::Vector3d* facing) const {
  ClosestPoint best;
  if (nodes_.empty()) return best;
  best.distance_squared = std::numeric_limits<double>::infinity();
  int32_t stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& n = nodes_[stack[--top]];
    if (box_distance_squared(p, n.lo, n.hi) >= best.distance_squared) continue;
    if (n.left < 0) {
      for (int32_t i = n.begin; i < n.end; ++i) {
        const int32_t f = order_[i];
        if (facing != nullptr &&
            !((vertex(f, 1) - vertex(f, 0)).cross(vertex(f, 2) - vertex(f, 0)).dot(*facing) > 0.0))
          continue;
        ClosestPoint c = closest_point_on_triangle(p, vertex(f, 0), vertex(f, 1), vertex(f, 2));
        if (c.distance_squared < best.distance_squared) {
          c.face = f;
          best = c;
        }
      }
      continue;
    }
    const double dl = box_distance_squared(p, nodes_[n.left].lo, nodes_[n.left].hi);
    const double dr = box_distance_squared(p, nodes_[n.right].lo, nodes_[n.right].hi);
    // Push the farther child first so the nearer one is visited next.
    if (dl < dr) {
      if (dr < best.distance_squared) stack[top++] = n.right;
      if (dl < best.distance_squared) stack[top++] = n.left;
    } else {
      if (dl < best.distance_squared) stack[top++] = n.left;
      if (dr < best.distance_squared) stack[top++] = n.right;
    }
  }
  return best;
}

}  // namespace texsal
