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

TEST(QuadricTest, DegenerateTriangleGivesZeroQuadric) {
  const AttributeQuadric q =
      AttributeQuadric::from_triangle(x5(0, 0, 0, 0, 0), x5(1, 0, 0, 1, 0), x5(2, 0, 0, 2, 0), 1.0);
  EXPECT_EQ(q.evaluate(x5(5, 5, 5, 5, 5)), 0.0);
}

}  // namespace
}  // namespace texsal
