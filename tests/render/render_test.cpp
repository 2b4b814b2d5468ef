// texsal/render: pictures of real meshes (PNGs, read back) that are not blank, centred and framed;
// the same on 1 and 2 threads; heat colours where the values put them; transparency; bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "support/test_helpers.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/image.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/render/renderer.h"

namespace texsal::render {
namespace {

const TexturedMesh& spot() {
  static const TexturedMesh m = load_mesh(test::corpus_mesh("keenan-crane/spot/spot_textured.obj"));
  return m;
}

// Coverage (alpha > 0 of a transparent frame) and its centroid, in fractions of the frame.
struct Coverage {
  double fraction = 0, cx = 0, cy = 0;
};
Coverage coverage_of(const Image& img) {
  Coverage c;
  double n = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      if (img.pixel(x, y)[3] > 0) {
        n += 1;
        c.cx += (x + 0.5) / img.width;
        c.cy += (y + 0.5) / img.height;
      }
  if (n > 0) {
    c.cx /= n;
    c.cy /= n;
  }
  c.fraction = n / (static_cast<double>(img.width) * img.height);
  return c;
}

RenderOptions small(Shading mode) {
  RenderOptions o;
  o.width = o.height = 160;
  o.mode = mode;
  o.transparent = true;
  return o;
}

TEST(Render, EveryCorpusMeshInEveryModeIsCentredAndFramed) {
  for (const test::ManifestMesh& entry : test::manifest_meshes()) {
    SCOPED_TRACE(entry.path);
    const TexturedMesh mesh = load_mesh(test::corpus_mesh(entry.path));
    const Renderer r(mesh);
    std::vector<float> values(mesh.num_faces());
    for (int32_t f = 0; f < mesh.num_faces(); ++f) values[f] = static_cast<float>(f % 97);
    for (Shading mode : {Shading::kTextured, Shading::kHeat, Shading::kBlend}) {
      const RenderOptions o = small(mode);
      const Camera cam = orbit_camera(r.sphere(), OrbitOptions{}, 1.0);
      const Frame f = r.render(cam, o, mode == Shading::kTextured ? nullptr : &values);
      // Checked on the PNG as written and read back, as a user's viewer would see it.
      const std::vector<uint8_t> png = encode_png(f.image);
      const Image back = decode_image(png.data(), png.size(), entry.path + ".png");
      ASSERT_EQ(back.channels, 4);
      const Coverage c = coverage_of(back);
      EXPECT_GT(c.fraction, 0.03) << "nearly blank";
      EXPECT_LT(c.fraction, 0.80) << "the mesh overflows the frame";
      EXPECT_NEAR(c.cx, 0.5, 0.15);
      EXPECT_NEAR(c.cy, 0.5, 0.15);
      EXPECT_EQ(f.covered_pixels > 0, c.fraction > 0);
    }
  }
}

TEST(Render, OneAndTwoThreadsGiveTheSameBytes) {
  const Renderer r(spot());
  RenderOptions o = small(Shading::kBlend);
  std::vector<float> values(spot().num_faces());
  for (int32_t f = 0; f < spot().num_faces(); ++f) values[f] = std::sin(0.01f * f);
  o.smooth_heat = true;
  const Camera cam = orbit_camera(r.sphere(), OrbitOptions{}, 1.0);
  o.threads = 1;
  const Frame a = r.render(cam, o, &values);
  o.threads = 2;
  const Frame b = r.render(cam, o, &values);
  EXPECT_EQ(a.image.pixels, b.image.pixels);
}

// Spot seen from +z (azimuth 0): its +x half is on the right of the picture. Values 0 on faces
// with centre x < the middle, 1 elsewhere: turbo's blue end on the left, its red end on the right.
TEST(Render, HeatColoursFollowTheValues) {
  const TexturedMesh& m = spot();
  const Renderer r(m);
  const double mid = r.sphere().center.x();
  std::vector<float> values(m.num_faces());
  for (int32_t f = 0; f < m.num_faces(); ++f) {
    double x = 0;
    for (int c = 0; c < 3; ++c) x += m.positions[3 * m.faces[3 * f + c]] / 3.0;
    values[f] = x < mid ? 0.f : 1.f;
  }
  RenderOptions o = small(Shading::kHeat);
  OrbitOptions orbit;
  orbit.azimuth = 0;
  orbit.elevation = 0;
  const Frame f = r.render(orbit_camera(r.sphere(), orbit, 1.0), o, &values);
  EXPECT_EQ(f.lo, 0.f);
  EXPECT_EQ(f.hi, 1.f);
  double red[2] = {0, 0}, blue[2] = {0, 0}, n[2] = {0, 0};
  for (int y = 0; y < f.image.height; ++y)
    for (int x = 0; x < f.image.width; ++x) {
      const uint8_t* p = f.image.pixel(x, y);
      if (p[3] < 255) continue;
      const int side = x < f.image.width / 2 ? 0 : 1;
      red[side] += p[0];
      blue[side] += p[2];
      n[side] += 1;
    }
  ASSERT_GT(n[0], 100);
  ASSERT_GT(n[1], 100);
  EXPECT_GT(red[1] / n[1], red[0] / n[0] + 20);
  EXPECT_GT(blue[0] / n[0], blue[1] / n[1] + 20);
}

TEST(Render, OpaqueBackgroundAndTransparentCorners) {
  const Renderer r(spot());
  RenderOptions o = small(Shading::kTextured);
  const Camera cam = orbit_camera(r.sphere(), OrbitOptions{}, 1.0);
  const Frame t = r.render(cam, o);
  EXPECT_EQ(t.image.pixel(0, 0)[3], 0);
  o.transparent = false;
  o.background = {10, 200, 30};
  const Frame b = r.render(cam, o);
  const uint8_t* p = b.image.pixel(0, 0);
  EXPECT_EQ(p[0], 10);
  EXPECT_EQ(p[1], 200);
  EXPECT_EQ(p[2], 30);
  EXPECT_EQ(p[3], 255);
}

TEST(Render, BadInputSaysWhat) {
  const Renderer r(spot());
  const Camera cam = orbit_camera(r.sphere(), OrbitOptions{}, 1.0);
  std::vector<float> wrong(10, 0.f);
  try {
    r.render(cam, small(Shading::kHeat), &wrong);
    ADD_FAILURE() << "no error";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("10 entries for a mesh of 5856 faces"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(r.render(cam, small(Shading::kHeat), nullptr), InvalidInputError);
  OrbitOptions inside;
  inside.distance = 0.5;
  EXPECT_THROW(orbit_camera(r.sphere(), inside, 1.0), InvalidInputError);
  EXPECT_THROW(Renderer(TexturedMesh{}), InvalidInputError);
}

}  // namespace
}  // namespace texsal::render
