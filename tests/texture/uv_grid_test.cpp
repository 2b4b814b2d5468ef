#include "texsal/texture/uv_grid.h"

#include <gtest/gtest.h>

#include "support/test_helpers.h"

namespace texsal {
namespace {

TEST(UvGrid, SquareAroundTallTriangle) {
  TexturedMesh m = test::tetrahedron();
  m.uvs = {0.25f, 0.25f, 0.5f, 0.25f, 0.25f, 0.75f};  // w = 0.25 (x: 0.5), h = 0.5 (y: 1.0)
  m.face_uvs.assign(12, 0);
  m.face_uvs[0] = 0;
  m.face_uvs[1] = 1;
  m.face_uvs[2] = 2;
  const std::vector<float> g = compute_uv_grids(m);
  ASSERT_EQ(g.size(), 4u * 81 * 3);
  // x in [-0.5, 0], y in [-0.5, 0.5]: w < h, so x0 = -0.5 - 0.25 = -0.75, s = 1.
  EXPECT_NEAR(g[0], -0.75f, 1e-7f);
  EXPECT_NEAR(g[1], -0.5f, 1e-7f);
  EXPECT_EQ(g[2], 0.f);
  // grid[0][8][0] = (x0 + s, y0); grid[0][0][8] = (x0, y0 + s).
  EXPECT_NEAR(g[(8 * 9 + 0) * 3 + 0], 0.25f, 1e-6f);
  EXPECT_NEAR(g[(8 * 9 + 0) * 3 + 1], -0.5f, 1e-6f);
  EXPECT_NEAR(g[(0 * 9 + 8) * 3 + 0], -0.75f, 1e-6f);
  EXPECT_NEAR(g[(0 * 9 + 8) * 3 + 1], 0.5f, 1e-6f);
  EXPECT_NEAR(g[(4 * 9 + 4) * 3 + 0], -0.25f, 1e-6f);
}

TEST(UvGrid, WideTriangleExpandsY) {
  TexturedMesh m = test::tetrahedron();
  m.uvs = {0.f, 0.5f, 1.f, 0.5f, 0.5f, 0.75f};  // w = 2 in x, h = 0.5 in y
  m.face_uvs.assign(12, 0);
  m.face_uvs[0] = 0;
  m.face_uvs[1] = 1;
  m.face_uvs[2] = 2;
  const std::vector<float> g = compute_uv_grids(m);
  // y in [0, 0.5]: y0 = 0 - (2 - 0.5)/2 = -0.75, s = 2.
  EXPECT_NEAR(g[1], -0.75f, 1e-7f);
  EXPECT_NEAR(g[0], -1.f, 1e-7f);
  EXPECT_NEAR(g[(0 * 9 + 8) * 3 + 1], 1.25f, 1e-6f);
}

TEST(UvGrid, ColourVarianceZeroOnFlatAndPositiveOnStripes) {
  TexturedMesh m = test::open_strip(1);
  Material mat;
  mat.base_color_image = 0;
  m.materials.push_back(mat);
  m.face_materials.assign(2, 0);
  m.images.push_back(test::make_image(8, 8, [](int, int) { return 0x336699u; }));
  std::vector<float> var = face_color_variance(m, Filter::kBilinear);
  ASSERT_EQ(var.size(), 2u);
  EXPECT_NEAR(var[0], 0.f, 1e-7f);
  EXPECT_NEAR(var[1], 0.f, 1e-7f);
  // Black/white vertical stripes of 1 texel: nearest sampling on a 9x9 grid sees both colours.
  m.images[0] = test::make_image(8, 8, [](int x, int) { return x % 2 ? 0xffffffu : 0u; });
  var = face_color_variance(m, Filter::kNearest);
  EXPECT_GT(var[0], 0.3f);  // a fair mix of 0 and 1 in 3 channels gives up to 0.75
  EXPECT_LE(var[0], 0.75f + 1e-6f);
}

}  // namespace
}  // namespace texsal
