#include "texsal/texture/sampling.h"

#include <gtest/gtest.h>

#include "support/test_helpers.h"

namespace texsal {
namespace {

// 4x2 image: red in the top row's left half, etc. Pixel value encodes (x, y) for exact checks.
unsigned xy_color(int x, int y) {
  return (static_cast<unsigned>(x * 60) << 16) | (y * 100 << 8) | 7;
}

TEST(Sampling, WrapCoordinate) {
  EXPECT_NEAR(wrap_coordinate(1.25, WrapMode::kRepeat), 0.25, 1e-12);
  EXPECT_NEAR(wrap_coordinate(-0.25, WrapMode::kRepeat), 0.75, 1e-12);
  EXPECT_NEAR(wrap_coordinate(1.25, WrapMode::kClampToEdge), 1.0, 1e-12);
  EXPECT_NEAR(wrap_coordinate(-3.0, WrapMode::kClampToEdge), 0.0, 1e-12);
  EXPECT_NEAR(wrap_coordinate(1.25, WrapMode::kMirroredRepeat), 0.75, 1e-12);
  EXPECT_NEAR(wrap_coordinate(-0.25, WrapMode::kMirroredRepeat), 0.25, 1e-12);
  EXPECT_NEAR(wrap_coordinate(2.25, WrapMode::kMirroredRepeat), 0.25, 1e-12);
}

TEST(Sampling, NearestHitsTexelCentresWithVUp) {
  const Image img = test::make_image(4, 2, xy_color);
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 4; ++x) {
      // Texel (x, y) with y = 0 the top row sits at v = 1 - (y + 0.5) / 2.
      const Eigen::Vector2f uv((x + 0.5f) / 4.f, 1.f - (y + 0.5f) / 2.f);
      for (Filter filter : {Filter::kNearest, Filter::kBilinear}) {
        const Eigen::Vector4f c =
            sample_image(img, uv, WrapMode::kRepeat, WrapMode::kRepeat, filter);
        EXPECT_NEAR(c[0], x * 60 / 255.f, 1e-5f) << x << "," << y;
        EXPECT_NEAR(c[1], y * 100 / 255.f, 1e-5f) << x << "," << y;
        EXPECT_NEAR(c[3], 1.f, 0.f);
      }
    }
  }
}

TEST(Sampling, BilinearInterpolatesAndWraps) {
  const Image img = test::make_image(4, 2, xy_color);
  // Halfway between texel x=1 and x=2 of the top row.
  const Eigen::Vector2f mid(0.5f, 0.75f);
  EXPECT_NEAR(sample_image(img, mid, WrapMode::kRepeat, WrapMode::kRepeat, Filter::kBilinear)[0],
              90 / 255.f, 1e-5f);
  // At u = 0 (left edge), repeat blends x=3 and x=0 half and half; clamp returns x=0.
  const Eigen::Vector2f edge(0.f, 0.75f);
  EXPECT_NEAR(sample_image(img, edge, WrapMode::kRepeat, WrapMode::kRepeat, Filter::kBilinear)[0],
              90 / 255.f, 1e-5f);
  EXPECT_NEAR(
      sample_image(img, edge, WrapMode::kClampToEdge, WrapMode::kRepeat, Filter::kBilinear)[0], 0.f,
      1e-6f);
  // Mirrored at u = 0 blends x=0 with its mirror image x=0.
  EXPECT_NEAR(
      sample_image(img, edge, WrapMode::kMirroredRepeat, WrapMode::kRepeat, Filter::kBilinear)[0],
      0.f, 1e-6f);
  // Repeat: u and u + 3 sample the same colour.
  const Eigen::Vector2f a(0.3f, 0.4f), b(3.3f, -1.6f);
  const Eigen::Vector4f ca =
      sample_image(img, a, WrapMode::kRepeat, WrapMode::kRepeat, Filter::kBilinear);
  const Eigen::Vector4f cb =
      sample_image(img, b, WrapMode::kRepeat, WrapMode::kRepeat, Filter::kBilinear);
  EXPECT_LT((ca - cb).cwiseAbs().maxCoeff(), 1e-4f);
}

TEST(Sampling, MaterialAppliesTransformAndFactor) {
  TexturedMesh mesh;
  mesh.images.push_back(test::make_image(4, 2, xy_color));
  Material m;
  m.base_color_image = 0;
  m.base_color = {0.5f, 1.f, 1.f, 1.f};
  m.uv_transform.scale = {0.5f, 1.f};
  m.uv_transform.offset = {0.5f, 0.f};
  // uv (0.25, 0.75) -> (0.625, 0.75): texel x=2 of the top row; red halved by the factor.
  const Eigen::Vector4f c = sample_material(mesh, m, {0.25f, 0.75f}, Filter::kNearest);
  EXPECT_NEAR(c[0], 0.5f * 120 / 255.f, 1e-5f);
  // 90 degree rotation: (1, 0) -> (0, 1).
  UvTransform rot;
  rot.rotation = static_cast<float>(M_PI / 2);
  const Eigen::Vector2f r = apply_uv_transform(rot, {1.f, 0.f});
  EXPECT_NEAR(r.x(), 0.f, 1e-6f);
  EXPECT_NEAR(r.y(), 1.f, 1e-6f);
  Material plain;
  plain.base_color = {0.2f, 0.3f, 0.4f, 1.f};
  EXPECT_NEAR(sample_material(mesh, plain, {0.1f, 0.1f}, Filter::kBilinear)[2], 0.4f, 1e-7f);
}

}  // namespace
}  // namespace texsal
