// AttributeQuadric (quadric.h): distances in R^5 and the optimal placement.
#include <gtest/gtest.h>

#include "texsal/simplify/quadric.h"

namespace texsal {
namespace {

Vector5d x5(double x, double y, double z, double u, double v) {
  Vector5d q;
  q << x, y, z, u, v;
  return q;
}

TEST(QuadricTest, PlaneTriangleMeasuresSquaredDistanceInPositionAndUv) {
  // Triangle in z = 0 with uv = (x, y): its 5D plane is {(x, y, 0, x, y)}.
  const AttributeQuadric q =
      AttributeQuadric::from_triangle(x5(0, 0, 0, 0, 0), x5(1, 0, 0, 1, 0), x5(0, 1, 0, 0, 1), 2.0);
  EXPECT_NEAR(q.evaluate(x5(0.3, 0.2, 0.0, 0.3, 0.2)), 0.0, 1e-12);
  // 0.5 off the plane in z: weight 2 x 0.25.
  EXPECT_NEAR(q.evaluate(x5(0.3, 0.2, 0.5, 0.3, 0.2)), 0.5, 1e-12);
  // uv off by (0.3, 0) at the right position: the 5D distance to the plane is 0.3 / sqrt(2)
  // (the plane's closest point splits the difference between x and u).
  EXPECT_NEAR(q.evaluate(x5(0.3, 0.2, 0.0, 0.6, 0.2)), 2.0 * 0.09 / 2.0, 1e-12);
}

TEST(QuadricTest, SinglePlaneHasNoUniqueMinimiser) {
  const AttributeQuadric q =
      AttributeQuadric::from_triangle(x5(0, 0, 0, 0, 0), x5(1, 0, 0, 1, 0), x5(0, 1, 0, 0, 1), 1.0);
  Vector5d x;
  EXPECT_FALSE(q.minimize(&x));
}

TEST(QuadricTest, ThreeFacesOfACornerPlaceTheVertexAtTheCorner) {
  // Three triangles in the planes x = 1, y = 2, z = 3 through the corner (1, 2, 3), each with the
  // constant uv (0.25, 0.5): the unique minimiser is the corner with that uv.
  const Eigen::Vector3d c(1, 2, 3);
  AttributeQuadric sum;
  for (int axis = 0; axis < 3; ++axis) {
    Eigen::Vector3d e1 = Eigen::Vector3d::Zero(), e2 = Eigen::Vector3d::Zero();
    e1[(axis + 1) % 3] = 1;
    e2[(axis + 2) % 3] = 1;
    auto lift = [](const Eigen::Vector3d& p) { return x5(p.x(), p.y(), p.z(), 0.25, 0.5); };
    sum += AttributeQuadric::from_triangle(lift(c), lift(c + e1), lift(c + e2), 1.0);
  }
  Vector5d x;
  ASSERT_TRUE(sum.minimize(&x));
  EXPECT_NEAR((x - x5(1, 2, 3, 0.25, 0.5)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(sum.evaluate(x), 0.0, 1e-9);
  // Moving off the corner costs: 0.1 along x leaves one plane (and the uv fixed).
  EXPECT_NEAR(sum.evaluate(x5(1.1, 2, 3, 0.25, 0.5)), 0.01, 1e-9);
}

TEST(QuadricTest, PackedMatrixIsTheSymmetricForm) {
  // A sum of a tilted triangle and a plane constraint, evaluated against the full form
  // x^T A x + 2 b.x + c built from at(); the minimiser zeroes the gradient A x + b.
  AttributeQuadric q = AttributeQuadric::from_triangle(
      x5(0, 0, 0, 0.1, 0.2), x5(1, 0, 0.5, 0.4, 0.2), x5(0, 1, 0.2, 0.1, 0.7), 1.5);
  q.add_scaled(AttributeQuadric::from_triangle(x5(0, 0, 0, 0.1, 0.2), x5(0, 1, 0.2, 0.1, 0.7),
                                               x5(-1, 0, 0.4, 0.0, 0.3), 1.0),
               2.0);
  q += AttributeQuadric::from_plane(Eigen::Vector3d(0, 0, 1), -0.1, 0.5);
  EXPECT_EQ(q.at(1, 3), q.at(3, 1));
  EXPECT_EQ(q.a[AttributeQuadric::index(2, 4)], q.at(4, 2));
  const Vector5d x = x5(0.3, -0.2, 0.7, 0.5, 0.1);
  double full = q.c;
  for (int i = 0; i < 5; ++i) {
    full += 2 * q.b[i] * x(i);
    for (int j = 0; j < 5; ++j) full += x(i) * q.at(i, j) * x(j);
  }
  EXPECT_GT(full, 0.01);
  EXPECT_NEAR(q.evaluate(x), full, 1e-12);
  // The plane alone: 0.5 x (z - 0.1)^2 at z = 0.7.
  EXPECT_NEAR(AttributeQuadric::from_plane(Eigen::Vector3d(0, 0, 1), -0.1, 0.5).evaluate(x),
              0.5 * 0.36, 1e-12);
  Vector5d m;
  ASSERT_TRUE(q.minimize(&m));
  for (int i = 0; i < 5; ++i) {
    double g = q.b[i];
    for (int j = 0; j < 5; ++j) g += q.at(i, j) * m(j);
    EXPECT_NEAR(g, 0.0, 1e-9) << i;
  }
  EXPECT_LE(q.evaluate(m), q.evaluate(x));
  // The minimiser of a sum, without forming it: the same numbers.
  const AttributeQuadric p = AttributeQuadric::from_plane(Eigen::Vector3d(1, 0, 0), 0.2, 3.0);
  AttributeQuadric sum = q;
  sum += p;
  Vector5d m1, m2;
  ASSERT_TRUE(sum.minimize(&m1));
  ASSERT_TRUE(AttributeQuadric::minimize_sum(q, p, &m2));
  EXPECT_EQ(m1, m2);
}

TEST(QuadricTest, DegenerateTriangleGivesZeroQuadric) {
  const AttributeQuadric q =
      AttributeQuadric::from_triangle(x5(0, 0, 0, 0, 0), x5(1, 0, 0, 1, 0), x5(2, 0, 0, 2, 0), 1.0);
  EXPECT_EQ(q.evaluate(x5(5, 5, 5, 5, 5)), 0.0);
}

}  // namespace
}  // namespace texsal
