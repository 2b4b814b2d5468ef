// Attribute quadrics over position and texture coordinate (Garland & Heckbert 1998, "Simplifying
// surfaces with color and texture using quadric error metrics"): a triangle with corners
// q_i = (x, y, z, s*u, s*v) spans a 2-plane in R^5 and its quadric measures the squared distance
// of a 5-vector from that plane. Summed over the triangles around a vertex, it is the error of
// moving the vertex (and its UV) to a new place; its minimiser is the optimal placement.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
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

  AttributeQuadric& operator+=(const AttributeQuadric& o) {
    a += o.a;
    b += o.b;
    c += o.c;
    return *this;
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
  /// A singular: then the caller falls back to candidate points). O(5^3).
  bool minimize(Vector5d* x) const {
    const Eigen::LDLT<Matrix5d> ldlt(a);
    if (ldlt.info() != Eigen::Success) return false;
    // A is positive semi-definite: reject it when the smallest pivot vanishes against the largest
    // (a singular or nearly singular system has no unique, stable minimiser).
    const Vector5d d = ldlt.vectorD();
    const double max_pivot = d.cwiseAbs().maxCoeff();
    if (!(max_pivot > 0.0) || !(d.minCoeff() > 1e-9 * max_pivot)) return false;
    *x = ldlt.solve(-b);
    return x->allFinite();
  }
};

}  // namespace texsal
