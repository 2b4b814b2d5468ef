#include "texsal/texture/network_inputs.h"

#include <gtest/gtest.h>

#include "support/npy_compare.h"
#include "support/test_helpers.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/mesh_io.h"

namespace texsal {
namespace {

TEST(NetworkInputs, SpotMatchesPublishedPreprocessing) {
  const TexturedMesh mesh = load_mesh(test::corpus_mesh("keenan-crane/spot/spot_textured.obj"));
  const Topology topo = build_topology(mesh);
  const NetworkInputs in = prepare_network_inputs(mesh, topo);
  EXPECT_EQ(in.num_faces, 5856);
  EXPECT_EQ(in.texture_height, 1024);
  EXPECT_EQ(in.texture_width, 1024);
  const std::string dir = test::temp_dir("spot-inputs");
  write_network_inputs(in, dir);
  test::expect_matches_reference(dir, test::reference_inputs(), 1e-5);
}

TEST(NetworkInputs, TextureIsFlippedAndResized) {
  TexturedMesh mesh = test::open_strip(1);
  Material mat;
  mat.base_color_image = 0;
  mesh.materials.push_back(mat);
  mesh.face_materials.assign(2, 0);
  // 4 wide x 2 high: top row white, bottom row black.
  mesh.images.push_back(test::make_image(4, 2, [](int, int y) { return y == 0 ? 0xffffffu : 0u; }));
  NetworkInputOptions opt;
  opt.texture_size = 2;  // already the shorter side: no resize
  NetworkInputs in = prepare_network_inputs(mesh, build_topology(mesh), opt);
  ASSERT_EQ(in.texture_height, 2);
  ASSERT_EQ(in.texture_width, 4);
  EXPECT_EQ(in.texture[0], 0.f);  // row 0 is the bottom of the image after the flip
  EXPECT_EQ(in.texture[4], 1.f);  // row 1 is the top
  opt.texture_size = 4;           // upsample x2: 4 x 8
  in = prepare_network_inputs(mesh, build_topology(mesh), opt);
  ASSERT_EQ(in.texture_height, 4);
  ASSERT_EQ(in.texture_width, 8);
  // torchvision bilinear (align_corners=False): output rows 0..3 sample source rows
  // max(0, (y+0.5)/2-0.5) = 0, 0.25, 0.75, 1.0 of the flipped image (black bottom first).
  EXPECT_NEAR(in.texture[0 * 8], 0.f, 1e-6f);
  EXPECT_NEAR(in.texture[1 * 8], 0.25f, 1e-6f);
  EXPECT_NEAR(in.texture[2 * 8], 0.75f, 1e-6f);
  EXPECT_NEAR(in.texture[3 * 8], 1.f, 1e-6f);
  opt.imagenet_normalize = true;
  in = prepare_network_inputs(mesh, build_topology(mesh), opt);
  EXPECT_NEAR(in.texture[0], (0.f - 0.485f) / 0.229f, 1e-5f);
}

TEST(NetworkInputs, ZeroAreaFaceIsRejectedUnlessAllowed) {
  TexturedMesh mesh = test::open_strip(2);
  // Collapse face 1 onto a line.
  const int32_t v = mesh.faces[3 * 1 + 2];
  const int32_t w = mesh.faces[3 * 1 + 0];
  for (int k = 0; k < 3; ++k) mesh.positions[3 * v + k] = mesh.positions[3 * w + k];
  try {
    prepare_network_inputs(mesh, build_topology(mesh));
    FAIL() << "expected InvalidInputError";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("zero area"), std::string::npos) << e.what();
  }
  NetworkInputOptions opt;
  opt.reject_degenerate = false;
  const NetworkInputs in = prepare_network_inputs(mesh, build_topology(mesh), opt);
  EXPECT_EQ(in.num_faces, 4);
}

}  // namespace
}  // namespace texsal
