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
/// units times the triangle-area weight. A is symmetric and kept packed (its upper triangle):
/// the simplifier sums and evaluates quadrics in its inner loop, 21 values instead of 31.
struct AttributeQuadric {
  /// A's upper triangle, row by row: (0,0) (0,1) .. (0,4) (1,1) .. (1,4) .. (4,4); see at().
  double a[15] = {};
  double b[5] = {};
  double c = 0.0;

  /// Index of A(i, j) in `a`, i <= j.
  static constexpr int index(int i, int j) { return i * 5 - i * (i - 1) / 2 + (j - i); }
  /// A(i, j) for any i, j.
  double at(int i, int j) const { return i <= j ? a[index(i, j)] : a[index(j, i)]; }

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
    // A = I - e1 e1^T - e2 e2^T, b = (q0.e1) e1 + (q0.e2) e2 - q0, c = |q0|^2 - (q0.e1)^2 - ...
#pragma GCC unroll 5
    for (int i = 0; i < 5; ++i)
#pragma GCC unroll 5
      for (int j = i; j < 5; ++j)
        q.a[index(i, j)] = ((i == j ? 1.0 : 0.0) - e1(i) * e1(j) - e2(i) * e2(j)) * weight;
    const double pe1 = q0.dot(e1), pe2 = q0.dot(e2);
    for (int i = 0; i < 5; ++i) q.b[i] = (pe1 * e1(i) + pe2 * e2(i) - q0(i)) * weight;
    q.c = (q0.dot(q0) - pe1 * pe1 - pe2 * pe2) * weight;
    return q;
  }

  /// The squared distance from the plane n.x + d = 0 in position space (n unit; UV free), times
  /// `weight`.
  static AttributeQuadric from_plane(const Eigen::Vector3d& n, double d, double weight) {
    AttributeQuadric q;
    for (int i = 0; i < 3; ++i) {
      for (int j = i; j < 3; ++j) q.a[index(i, j)] = n(i) * n(j) * weight;
      q.b[i] = d * n(i) * weight;
    }
    q.c = d * d * weight;
    return q;
  }

  AttributeQuadric& operator+=(const AttributeQuadric& o) {
    for (int i = 0; i < 15; ++i) a[i] += o.a[i];
    for (int i = 0; i < 5; ++i) b[i] += o.b[i];
    c += o.c;
    return *this;
  }
  /// *this += s * o.
  void add_scaled(const AttributeQuadric& o, double s) {
    for (int i = 0; i < 15; ++i) a[i] += s * o.a[i];
    for (int i = 0; i < 5; ++i) b[i] += s * o.b[i];
    c += s * o.c;
  }

  /// Q(x), clamped at 0 (it is a sum of squares; rounding can make it slightly negative).
  double evaluate(const Vector5d& x) const {
    double v = c;
#pragma GCC unroll 5
    for (int i = 0; i < 5; ++i) {
      double row = 0.5 * a[index(i, i)] * x(i) + b[i];
#pragma GCC unroll 4
      for (int j = i + 1; j < 5; ++j) row += a[index(i, j)] * x(j);
      v += 2.0 * row * x(i);
    }
    return v > 0.0 ? v : 0.0;
  }

  /// The minimiser of Q, if A is well conditioned (a face plane alone, or a flat region, leaves
  /// A singular: then the caller falls back to candidate points). A is positive semi-definite, so
  /// an unpivoted LDL^T is stable; a pivot that vanishes against the largest (ratio 1e-9) means no
  /// unique, stable minimiser. O(5^3), fixed-size loops, no pivot search (the simplifier calls it
  /// once per evaluated collapse; Eigen's pivoted LDLT was 12 % of its time).
  bool minimize(Vector5d* x) const {
    return solve([this](int k) { return a[k]; }, [this](int i) { return b[i]; }, x);
  }
  /// The minimiser of p + q, without forming the sum (the simplifier's optimal placement).
  static bool minimize_sum(const AttributeQuadric& p, const AttributeQuadric& q, Vector5d* x) {
    return solve([&](int k) { return p.a[k] + q.a[k]; }, [&](int i) { return p.b[i] + q.b[i]; }, x);
  }

 private:
  // A x = -b by LDL^T; `am(k)` is the packed A, `bv(i)` b, each read once.
  template <typename AM, typename BV>
  static bool solve(const AM& am, const BV& bv, Vector5d* x) {
    double l[5][5], d[5];
#pragma GCC unroll 5
    for (int j = 0; j < 5; ++j) {
      double v = am(index(j, j));
#pragma GCC unroll 4
      for (int k = 0; k < j; ++k) v -= l[j][k] * l[j][k] * d[k];
      if (!(v > 0.0)) return false;
      d[j] = v;
      const double inv = 1.0 / v;
#pragma GCC unroll 4
      for (int i = j + 1; i < 5; ++i) {
        double w = am(index(j, i));
#pragma GCC unroll 4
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
#pragma GCC unroll 5
    for (int i = 0; i < 5; ++i) {
      double v = -bv(i);
#pragma GCC unroll 4
      for (int k = 0; k < i; ++k) v -= l[i][k] * y[k];
      y[i] = v;
    }
#pragma GCC unroll 5
    for (int i = 4; i >= 0; --i) {
      double v = y[i] / d[i];
#pragma GCC unroll 4
      for (int k = i + 1; k < 5; ++k) v -= l[k][i] * (*x)(k);
      (*x)(i) = v;
    }
    return x->allFinite();
  }
};

}  // namespace texsal
