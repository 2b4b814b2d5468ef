// Attribute quadrics over position and texture coordinate (Garland & Heckbert 1998, "Simplifying
// surfaces with color and texture using quadric error metrics"): a triangle with corners
// q_i = (x, y, z, s*u, s*v) spans a 2-plane in R^5 and its quadric measures the squared distance
// of a 5-vector from that plane. Summed over the triangles around a vertex, it is the error of
// moving the vertex (and its UV) to a new place; its minimiser is the optimal placement.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace texsal {

using Vector5d = Eigen::Matrix<double, 5, 1>;
using Matrix5d = Eigen::Matrix<double, 5, 5>;

/// Q(x) = x^T A x + 2 b^T x + c over x = (position, uv_weight * uv). Units: squared position
/// units times the triangle-area weight.
struct AttributeQuadric {
  Matrix5d a = Matrix5d::Zero();
  Vector5d b = Vector5d::Zero();
  double c = 0.0;

  /// The quadric of the 5D triangle (q0, q1, q2), times `weight` (usually its 3D area times the
  /// importance). A triangle that is degenerate in 5D gives the zero quadric.
  static AttributeQuadric from_triangle(const Vector5d& q0, const Vector5d& q1, const Vector5d& q2,
                                        double weight) {
    AttributeQuadric q;
    Vector5d e1 = q1 - q0;
    const double l1 = e1.norm();
    if (!(l1 > 0.0)) return q;
    e1 /= l1;
    Vector5d e2 = q2 - q0;
    e2 -= e1.dot(e2) * e1;
    const double l2 = e2.norm();
    if (!(l2 > 1e-12 * l1)) return q;
    e2 /= l2;
    q.a = Matrix5d::Identity() - e1 * e1.transpose() - e2 * e2.transpose();
    const double pe1 = q0.dot(e1), pe2 = q0.dot(e2);
    q.b = pe1 * e1 + pe2 * e2 - q0;
    q.c = q0.dot(q0) - pe1 * pe1 - pe2 * pe2;
    q.a *= weight;
    q.b *= weight;
    q.c *= weight;
    return q;
  }

  /// The squared distance from the plane n.x + d = 0 in position space (n unit; UV free), times
  /// `weight`.
  static AttributeQuadric from_plane(const Eigen::Vector3d& n, double d, double weight) {
    AttributeQuadric q;
    q.a.topLeftCorner<3, 3>() = n * n.transpose();
    q.b.head<3>() = d * n;
    q.c = d * d;
    q *= weight;
    return q;
  }

  AttributeQuadric& operator+=(const AttributeQuadric& o) {
    a += o.a;
    b += o.b;
    c += o.c;
    return *this;
  }
  /// *this += s * o, without a temporary.
  void add_scaled(const AttributeQuadric& o, double s) {
    a.noalias() += s * o.a;
    b.noalias() += s * o.b;
    c += s * o.c;
  }
  AttributeQuadric& operator*=(double s) {
    a *= s;
    b *= s;
    c *= s;
    return *this;
  }

  /// Q(x), clamped at 0 (it is a sum of squares; rounding can make it slightly negative).
  double evaluate(const Vector5d& x) const {
    const double v = x.dot(a * x) + 2.0 * b.dot(x) + c;
    return v > 0.0 ? v : 0.0;
  }

  /// The minimiser of Q, if A is well conditioned (a face plane alone, or a flat region, leaves
  /// A singular: then the caller falls back to candidate points). A is positive semi-definite, so
  /// an unpivoted LDL^T is stable; a pivot that vanishes against the largest (ratio 1e-9) means no
  /// unique, stable minimiser. O(5^3), fixed-size loops, no pivot search (the simplifier calls it
  /// once per evaluated collapse; Eigen's pivoted LDLT was 12 % of its time).
  bool minimize(Vector5d* x) const {
    double l[5][5], d[5];
    for (int j = 0; j < 5; ++j) {
      double v = a(j, j);
      for (int k = 0; k < j; ++k) v -= l[j][k] * l[j][k] * d[k];
      if (!(v > 0.0)) return false;
      d[j] = v;
      const double inv = 1.0 / v;
      for (int i = j + 1; i < 5; ++i) {
        double w = a(i, j);
        for (int k = 0; k < j; ++k) w -= l[i][k] * l[j][k] * d[k];
        l[i][j] = w * inv;
      }
    }
    double max_pivot = d[0], min_pivot = d[0];
    for (int j = 1; j < 5; ++j) {
      max_pivot = std::max(max_pivot, d[j]);
      min_pivot = std::min(min_pivot, d[j]);
    }
    if (!(min_pivot > 1e-9 * max_pivot)) return false;
    double y[5];
    for (int i = 0; i < 5; ++i) {
      double v = -b(i);
      for (int k = 0; k < i; ++k) v -= l[i][k] * y[k];
      y[i] = v;
    }
    for (int i = 4; i >= 0; --i) {
      double v = y[i] / d[i];
      for (int k = i + 1; k < 5; ++k) v -= l[k][i] * (*x)(k);
      (*x)(i) = v;
    }
    return x->allFinite();
  }
};

}  // namespace texsal
