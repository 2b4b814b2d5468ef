// Tests for obj_io.h: loading the shared OBJ assets, the OBJ/MTL features texsal relies on, every
// error case, and the save/load round trip.
#include "texsal/mesh/obj_io.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "support/test_helpers.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/image.h"

namespace texsal {
namespace {

namespace fs = std::filesystem;
using test::corpus_dir;
using test::corpus_mesh;
using test::read_text;
using test::temp_dir;
using test::write_text;

// ---------------------------------------------------------------------------------------------
// Helpers

void write_bytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
}

std::vector<uint8_t> read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// Writes a small PNG (w x h, a colour gradient) and returns its path.
std::string write_png(const std::string& path, int w = 4, int h = 2) {
  const Image img = test::make_image(
      w, h, [](int x, int y) { return static_cast<unsigned>(((x * 40) << 16) | (y * 90)); });
  write_bytes(path, encode_png(img));
  return path;
}

/// The exception message of `f()`, which must throw E (a GoogleTest failure otherwise).
template <typename E, typename F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "threw the wrong exception type: " << e.what();
    return "";
  }
  ADD_FAILURE() << "did not throw";
  return "";
}

int count_lines(const std::string& s) {
  return static_cast<int>(std::count(s.begin(), s.end(), '\n'));
}

/// Asserts that two meshes have the same geometry, UVs, face order, materials and images.
void expect_same_mesh(const TexturedMesh& a, const TexturedMesh& b) {
  ASSERT_EQ(a.positions.size(), b.positions.size());
  for (size_t i = 0; i < a.positions.size(); ++i) {
    ASSERT_FLOAT_EQ(a.positions[i], b.positions[i]) << "position component " << i;
  }
  ASSERT_EQ(a.uvs.size(), b.uvs.size());
  for (size_t i = 0; i < a.uvs.size(); ++i) ASSERT_FLOAT_EQ(a.uvs[i], b.uvs[i]) << "uv " << i;
  ASSERT_EQ(a.colors.size(), b.colors.size());
  for (size_t i = 0; i < a.colors.size(); ++i) ASSERT_FLOAT_EQ(a.colors[i], b.colors[i]);
  EXPECT_EQ(a.faces, b.faces);
  EXPECT_EQ(a.face_uvs, b.face_uvs);
  EXPECT_EQ(a.face_materials, b.face_materials);
  ASSERT_EQ(a.materials.size(), b.materials.size());
  for (size_t i = 0; i < a.materials.size(); ++i) {
    const Material &ma = a.materials[i], &mb = b.materials[i];
    EXPECT_EQ(ma.name, mb.name);
    for (int k = 0; k < 4; ++k) EXPECT_FLOAT_EQ(ma.base_color[k], mb.base_color[k]) << ma.name;
    EXPECT_EQ(ma.base_color_image, mb.base_color_image) << ma.name;
    EXPECT_EQ(ma.wrap_u, mb.wrap_u) << ma.name;
    EXPECT_EQ(ma.wrap_v, mb.wrap_v) << ma.name;
    for (int k = 0; k < 2; ++k) {
      EXPECT_FLOAT_EQ(ma.uv_transform.offset[k], mb.uv_transform.offset[k]) << ma.name;
      EXPECT_FLOAT_EQ(ma.uv_transform.scale[k], mb.uv_transform.scale[k]) << ma.name;
    }
  }
  ASSERT_EQ(a.images.size(), b.images.size());
  for (size_t i = 0; i < a.images.size(); ++i) {
    EXPECT_EQ(a.images[i].width, b.images[i].width);
    EXPECT_EQ(a.images[i].height, b.images[i].height);
    EXPECT_EQ(a.images[i].channels, b.images[i].channels);
    EXPECT_TRUE(a.images[i].pixels == b.images[i].pixels) << "image " << i << " pixels differ";
  }
}

/// Triangle counts of the OBJ rows of the corpus's MANIFEST.txt, keyed by path under meshes/.
std::map<std::string, int64_t> manifest_triangles() {
  std::map<std::string, int64_t> out;
  for (const test::ManifestMesh& m : test::manifest_meshes()) {
    if (fs::path(m.path).extension() == ".obj") out[m.path] = m.faces;
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// The corpus's OBJ assets (tests/data/meshes)

struct SharedObj {
  const char* rel;
  int32_t faces, vertices, uvs;
  size_t materials, images;
};

// Faces from MANIFEST.txt (triangles after fan triangulation); vertices and vt from its details
// column; materials and distinct map_Kd files counted in the .mtl files.
const SharedObj kSharedObjs[] = {
    {"keenan-crane/spot/spot_textured.obj", 5856, 2930, 3225, 1, 1},
    {"keenan-crane/spot/spot_triangulated.obj", 5856, 2930, 3225, 0, 0},
    {"keenan-crane/blub/blub_textured.obj", 14208, 7106, 7317, 1, 1},
    {"sweethome3d/boyStanding/boyStanding.obj", 17000, 9355, 7334, 12, 9},
    {"sweethome3d/bulldog/bulldog.obj", 17760, 8970, 6251, 5, 1},
    {"sweethome3d/dafTruck/dafTruck.obj", 5516, 5270, 5408, 5, 1},
    {"sweethome3d/teddyBear/teddyBear.obj", 27552, 13859, 7831, 2, 1},
};

TEST(ObjSharedMeshes, EveryObjLoadsWithTheManifestFaceCount) {
  const std::string root = corpus_dir() + "/meshes";
  std::set<std::string> on_disk;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (e.path().extension() == ".obj") on_disk.insert(fs::relative(e.path(), root).string());
  }
  std::set<std::string> listed;
  for (const SharedObj& s : kSharedObjs) listed.insert(s.rel);
  EXPECT_EQ(on_disk, listed) << "an OBJ was added to or removed from tests/data/meshes";

  const std::map<std::string, int64_t> manifest = manifest_triangles();
  EXPECT_EQ(manifest.size(), on_disk.size());
  for (const SharedObj& s : kSharedObjs) {
    SCOPED_TRACE(s.rel);
    testing::internal::CaptureStderr();
    const TexturedMesh m = load_obj(corpus_mesh(s.rel));
    const std::string err = testing::internal::GetCapturedStderr();
    EXPECT_EQ(err, "") << "the corpus assets load without warnings";
    EXPECT_NO_THROW(validate(m));
    ASSERT_TRUE(manifest.count(s.rel));
    EXPECT_EQ(m.num_faces(), manifest.at(s.rel));
    EXPECT_EQ(m.num_faces(), s.faces);
    EXPECT_EQ(m.num_vertices(), s.vertices);
    EXPECT_EQ(m.num_uvs(), s.uvs);
    EXPECT_EQ(m.face_uvs.size(), m.faces.size()) << "every corpus mesh has texcoords";
    EXPECT_EQ(std::count(m.face_uvs.begin(), m.face_uvs.end(), kNone), 0);
    EXPECT_EQ(m.face_materials.size(), static_cast<size_t>(m.num_faces()));
    EXPECT_EQ(m.materials.size(), s.materials);
    EXPECT_EQ(m.images.size(), s.images);
    EXPECT_TRUE(m.colors.empty());
    EXPECT_EQ(m.source_path, corpus_mesh(s.rel));
    if (s.materials > 0) {  // every face of these files follows a usemtl of a defined material
      EXPECT_EQ(std::count(m.face_materials.begin(), m.face_materials.end(), kNone), 0);
    } else {
      EXPECT_EQ(std::count(m.face_materials.begin(), m.face_materials.end(), kNone), m.num_faces());
    }
  }
}

TEST(ObjSharedMeshes, SpotHasOneMaterialWithA1024Image) {
  const TexturedMesh m = load_obj(corpus_mesh("keenan-crane/spot/spot_textured.obj"));
  ASSERT_EQ(m.materials.size(), 1u);
  const Material& mat = m.materials[0];
  EXPECT_EQ(mat.name, "spot");
  EXPECT_FLOAT_EQ(mat.base_color[0], 1.f);
  EXPECT_FLOAT_EQ(mat.base_color[3], 1.f);
  EXPECT_TRUE(mat.uv_transform.is_identity());
  EXPECT_EQ(mat.wrap_u, WrapMode::kRepeat);
  ASSERT_EQ(mat.base_color_image, 0);
  ASSERT_EQ(m.images.size(), 1u);
  const Image& img = m.images[0];
  EXPECT_EQ(img.width, 1024);
  EXPECT_EQ(img.height, 1024);
  EXPECT_EQ(img.channels, 3);
  EXPECT_EQ(img.name, "spot_texture.png");
  EXPECT_EQ(img.mime_type, "image/png");
  EXPECT_EQ(img.encoded, read_bytes(corpus_mesh("keenan-crane/spot/spot_texture.png")));
  EXPECT_EQ(m.face_image(0), &m.images[0]);
  EXPECT_EQ(m.face_image(m.num_faces() - 1), &m.images[0]);
  // First face of the file: "f 739/1 735/2 736/3".
  EXPECT_EQ((std::vector<int32_t>(m.faces.begin(), m.faces.begin() + 3)),
            (std::vector<int32_t>{738, 734, 735}));
  EXPECT_EQ((std::vector<int32_t>(m.face_uvs.begin(), m.face_uvs.begin() + 3)),
            (std::vector<int32_t>{0, 1, 2}));
  // First vertex: "v 0.348799 -0.334989 -0.0832331".
  EXPECT_FLOAT_EQ(m.positions[0], 0.348799f);
  EXPECT_FLOAT_EQ(m.positions[1], -0.334989f);
  EXPECT_FLOAT_EQ(m.positions[2], -0.0832331f);
}

TEST(ObjSharedMeshes, MaterialsSharingAFileShareOneImage) {
  const TexturedMesh truck = load_obj(corpus_mesh("sweethome3d/dafTruck/dafTruck.obj"));
  ASSERT_EQ(truck.materials.size(), 5u);
  for (const Material& mat : truck.materials) EXPECT_EQ(mat.base_color_image, 0) << mat.name;
  EXPECT_EQ(truck.images[0].name, "DAF_XF.jpg");
  EXPECT_EQ(truck.images[0].mime_type, "image/jpeg");

  const TexturedMesh boy = load_obj(corpus_mesh("sweethome3d/boyStanding/boyStanding.obj"));
  std::map<std::string, int32_t> image_of;
  for (const Material& mat : boy.materials) image_of[mat.name] = mat.base_color_image;
  // RL_Skin.002, RL_Skin01.002 and Skin.002 all use Boy_Standing_3.jpg.
  ASSERT_NE(image_of.at("RL_Skin.002"), kNone);
  EXPECT_EQ(image_of.at("RL_Skin01.002"), image_of.at("RL_Skin.002"));
  EXPECT_EQ(image_of.at("Skin.002"), image_of.at("RL_Skin.002"));
  EXPECT_EQ(boy.images[image_of.at("RL_Skin.002")].name, "Boy_Standing_3.jpg");
  EXPECT_NE(image_of.at("RL_Iris.002"), image_of.at("RL_Skin.002"));
}

TEST(ObjSharedMeshes, BulldogKdAndMaterialsWithoutImage) {
  const TexturedMesh m = load_obj(corpus_mesh("sweethome3d/bulldog/bulldog.obj"));
  ASSERT_EQ(m.materials.size(), 5u);
  EXPECT_EQ(m.materials[0].name, "peau");
  EXPECT_FLOAT_EQ(m.materials[0].base_color[0], 0.35f);
  EXPECT_FLOAT_EQ(m.materials[0].base_color[1], 0.24f);
  EXPECT_FLOAT_EQ(m.materials[0].base_color[2], 0.12f);
  EXPECT_EQ(m.materials[0].base_color_image, 0);
  EXPECT_EQ(m.materials[2].name, "collier_noir");
  EXPECT_FLOAT_EQ(m.materials[2].base_color[0], 0.138092f);
  EXPECT_EQ(m.materials[2].base_color_image, kNone);
  // The bulldog file holds quads: 8956 polygons become 17760 triangles.
  EXPECT_EQ(m.num_faces(), 17760);
}

// ---------------------------------------------------------------------------------------------
// Features on small written files

TEST(ObjLoad, FanTriangulatesPolygonsInFileOrder) {
  const std::string dir = temp_dir("obj-fan");
  const std::string obj = write_text(dir + "/poly.obj",
                                     "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv -1 0.5 0\n"
                                     "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 0.5\n"
                                     "f 1/1 2/2 3/3\n"
                                     "f 1/1 2/2 3/3 4/4\n"
                                     "f 5/5 1/1 2/2 3/3 4/4\n"
                                     "f 4/4 3/3 2/2\n");
  const TexturedMesh m = load_obj(obj);
  // triangle, quad (2), pentagon (3), triangle: 7 faces, fan from each polygon's first corner.
  const std::vector<int32_t> expected = {0, 1, 2,                    //
                                         0, 1, 2, 0, 2, 3,           //
                                         4, 0, 1, 4, 1, 2, 4, 2, 3,  //
                                         3, 2, 1};
  EXPECT_EQ(m.num_faces(), 7);
  EXPECT_EQ(m.faces, expected);
  EXPECT_EQ(m.face_uvs, expected) << "texcoord indices follow the same corners";
  EXPECT_EQ(m.face_materials, std::vector<int32_t>(7, kNone));
  EXPECT_TRUE(m.materials.empty());
}

TEST(ObjLoad, NegativeIndicesAreRelativeToTheCurrentEnd) {
  const std::string dir = temp_dir("obj-neg");
  const std::string obj = write_text(dir + "/neg.obj",
                                     "v 0 0 0\nv 1 0 0\nv 0 1 0\n"
                                     "vt 0 0\nvt 1 0\nvt 0 1\n"
                                     "f -3/-3 -2/-2 -1/-1\n"
                                     "v 0 0 1\nv 1 0 1\nv 0 1 1\nv 1 1 1\n"
                                     "vt 0.5 0.5\n"
                                     "f -4/-1 -3/-2 -2/-3 -1/-4\n"
                                     "f 1 -1 -2\n");
  const TexturedMesh m = load_obj(obj);
  ASSERT_EQ(m.num_faces(), 4);
  EXPECT_EQ(m.faces, (std::vector<int32_t>{0, 1, 2, 3, 4, 5, 3, 5, 6, 0, 6, 5}));
  // At the second face there are 4 vt: -1 -> 3, -2 -> 2, -3 -> 1, -4 -> 0.
  EXPECT_EQ(m.face_uvs, (std::vector<int32_t>{0, 1, 2, 3, 2, 1, 3, 1, 0, kNone, kNone, kNone}));
  EXPECT_FLOAT_EQ(m.position(6).z(), 1.f);
}

TEST(ObjLoad, VertexColoursOnlyWhenTheFileHasThem) {
  const std::string dir = temp_dir("obj-colour");
  const TexturedMesh c = load_obj(write_text(dir + "/c.obj",
                                             "v 0 0 0 1 0 0\nv 1 0 0 0 0.5 0\nv 0 1 0 0 0 0.25\n"
                                             "f 1 2 3\n"));
  EXPECT_EQ(c.colors, (std::vector<float>{1, 0, 0, 0, 0.5f, 0, 0, 0, 0.25f}));
  EXPECT_EQ(c.positions, (std::vector<float>{0, 0, 0, 1, 0, 0, 0, 1, 0}));
  EXPECT_TRUE(c.face_uvs.empty()) << "no vt in the file";

  const TexturedMesh plain =
      load_obj(write_text(dir + "/p.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"));
  EXPECT_TRUE(plain.colors.empty());

  testing::internal::CaptureStderr();
  const TexturedMesh partial =
      load_obj(write_text(dir + "/partial.obj", "v 0 0 0 1 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"));
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_TRUE(partial.colors.empty());
  EXPECT_NE(err.find("only 1 of 3 vertices have colours"), std::string::npos) << err;
}

TEST(ObjLoad, CornersWithoutTexcoordGetNone) {
  const std::string dir = temp_dir("obj-mixed-uv");
  const TexturedMesh m = load_obj(write_text(
      dir + "/m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0.25 0.75\nvn 0 0 1\nf 1/1/1 2//1 3\n"));
  EXPECT_EQ(m.face_uvs, (std::vector<int32_t>{0, kNone, kNone}));
  EXPECT_FLOAT_EQ(m.corner_uv(0, 0).x(), 0.25f);
  EXPECT_FLOAT_EQ(m.corner_uv(0, 0).y(), 0.75f);
}

TEST(ObjLoad, CrLfInlineCommentsAndBomAreHandled) {
  const std::string dir = temp_dir("obj-crlf");
  const TexturedMesh m = load_obj(write_text(
      dir + "/crlf.obj",
      "\xEF\xBB\xBFv 0 0 0\r\nv 1 0 0 # a comment\r\nv 0 1 0\r\n\r\nf 1 2 3 # one triangle\r\n"));
  EXPECT_EQ(m.num_vertices(), 3);
  EXPECT_EQ(m.faces, (std::vector<int32_t>{0, 1, 2}));
  // Line numbers stay right with CRLF: the bad face is on line 5.
  const std::string bad =
      write_text(dir + "/bad.obj", "v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\n\r\nf 1 2 9\r\n");
  const std::string msg = message_of<InvalidInputError>([&] { load_obj(bad); });
  EXPECT_NE(msg.find("bad.obj:5:"), std::string::npos) << msg;
}

TEST(ObjLoad, MapKdOptionsSetUvTransformAndWrap) {
  const std::string dir = temp_dir("obj-mapkd");
  write_png(dir + "/mats/tex/a.png", 4, 2);
  write_png(dir + "/mats/b.png", 2, 2);
  write_text(dir + "/mats/m.mtl",
             "newmtl two_values\n"
             "Kd 1 1 1\n"
             "map_Kd -o 0.25 0.5 -s 2 3 -clamp on tex\\a.png\n"  // backslash, relative to the MTL
             "newmtl three_values\n"
             "map_Kd -s 4 5 1 -o 0.125 0.375 0 -clamp off -bm 1 b.png\n"
             "newmtl plain\n"
             "map_Kd tex/a.png\n");
  const std::string obj = write_text(dir + "/scene.obj",
                                     "mtllib mats\\m.mtl\n"
                                     "v 0 0 0\nv 1 0 0\nv 0 1 0\n"
                                     "usemtl two_values\nf 1 2 3\n"
                                     "usemtl three_values\nf 1 2 3\n"
                                     "usemtl plain\nf 1 2 3\n");
  const TexturedMesh m = load_obj(obj);
  ASSERT_EQ(m.materials.size(), 3u);
  const Material &two = m.materials[0], &three = m.materials[1], &plain = m.materials[2];
  EXPECT_EQ(two.name, "two_values");
  EXPECT_FLOAT_EQ(two.uv_transform.offset[0], 0.25f);
  EXPECT_FLOAT_EQ(two.uv_transform.offset[1], 0.5f);
  EXPECT_FLOAT_EQ(two.uv_transform.scale[0], 2.f);
  EXPECT_FLOAT_EQ(two.uv_transform.scale[1], 3.f);
  EXPECT_EQ(two.wrap_u, WrapMode::kClampToEdge);
  EXPECT_EQ(two.wrap_v, WrapMode::kClampToEdge);
  EXPECT_FLOAT_EQ(three.uv_transform.offset[0], 0.125f);
  EXPECT_FLOAT_EQ(three.uv_transform.offset[1], 0.375f);
  EXPECT_FLOAT_EQ(three.uv_transform.scale[0], 4.f);
  EXPECT_FLOAT_EQ(three.uv_transform.scale[1], 5.f);
  EXPECT_EQ(three.wrap_u, WrapMode::kRepeat);
  EXPECT_TRUE(plain.uv_transform.is_identity());
  EXPECT_EQ(plain.wrap_v, WrapMode::kRepeat);
  // Images: a.png (shared by two_values and plain) and b.png, in order of first reference.
  ASSERT_EQ(m.images.size(), 2u);
  EXPECT_EQ(two.base_color_image, 0);
  EXPECT_EQ(plain.base_color_image, 0);
  EXPECT_EQ(three.base_color_image, 1);
  EXPECT_EQ(m.images[0].name, "a.png");
  EXPECT_EQ(m.images[0].width, 4);
  EXPECT_EQ(m.images[0].height, 2);
  EXPECT_EQ(m.images[1].name, "b.png");
  EXPECT_EQ(m.face_materials, (std::vector<int32_t>{0, 1, 2}));
}

TEST(ObjLoad, KdAndDissolveGiveBaseColour) {
  const std::string dir = temp_dir("obj-kd");
  write_text(dir + "/k.mtl",
             "newmtl red_half\nKd 0.8 0.1 0.2\nd 0.5\n"
             "newmtl tr\nKd 0 1 0\nTr 0.25\n"
             "newmtl no_kd\nKs 1 1 1\n");
  const TexturedMesh m = load_obj(
      write_text(dir + "/k.obj", "mtllib k.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl tr\nf 1 2 3\n"));
  ASSERT_EQ(m.materials.size(), 3u);
  const auto& a = m.materials[0].base_color;
  EXPECT_FLOAT_EQ(a[0], 0.8f);
  EXPECT_FLOAT_EQ(a[1], 0.1f);
  EXPECT_FLOAT_EQ(a[2], 0.2f);
  EXPECT_FLOAT_EQ(a[3], 0.5f);
  EXPECT_FLOAT_EQ(m.materials[1].base_color[1], 1.f);
  EXPECT_FLOAT_EQ(m.materials[1].base_color[3], 0.75f) << "alpha = 1 - Tr";
  // No Kd: white, so that a texture would show unscaled (tinyobjloader would give 0 here).
  for (int k = 0; k < 4; ++k) EXPECT_FLOAT_EQ(m.materials[2].base_color[k], 1.f);
  EXPECT_EQ(m.face_materials, (std::vector<int32_t>{1}));
}

TEST(ObjLoad, SeveralMaterialsFollowUsemtlInFileOrder) {
  const std::string dir = temp_dir("obj-mats");
  write_png(dir + "/shared.png");
  write_text(dir + "/m.mtl",
             "newmtl wood\nKd 1 1 1\nmap_Kd shared.png\n"
             "newmtl metal\nKd 0.5 0.5 0.5\nmap_Kd shared.png\n"
             "newmtl paint\nKd 0 0 1\n");
  const std::string obj = write_text(dir + "/mats.obj",
                                     "mtllib m.mtl\n"
                                     "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n"
                                     "f 1 2 3\n"  // before any usemtl
                                     "usemtl metal\nf 1 2 3\nf 2 4 3\n"
                                     "g other\nusemtl paint\nf 1 2 4 3\n"
                                     "usemtl nonexistent\nf 1 2 3\n"
                                     "usemtl wood\nf 1 2 3\n"
                                     "usemtl metal\nf 3 2 1\n");
  testing::internal::CaptureStderr();
  const TexturedMesh m = load_obj(obj);
  const std::string err = testing::internal::GetCapturedStderr();
  ASSERT_EQ(m.materials.size(), 3u);
  EXPECT_EQ(m.materials[0].name, "wood");
  EXPECT_EQ(m.materials[1].name, "metal");
  EXPECT_EQ(m.materials[2].name, "paint");
  EXPECT_EQ(m.face_materials, (std::vector<int32_t>{kNone, 1, 1, 2, 2, kNone, 0, 1}));
  ASSERT_EQ(m.images.size(), 1u) << "wood and metal share shared.png";
  EXPECT_EQ(m.materials[0].base_color_image, 0);
  EXPECT_EQ(m.materials[1].base_color_image, 0);
  EXPECT_EQ(m.materials[2].base_color_image, kNone);
  EXPECT_EQ(m.face_image(0), nullptr);
  EXPECT_EQ(m.face_image(6), &m.images[0]);
  // One warning for the unknown material, with its line.
  EXPECT_EQ(count_lines(err), 1) << err;
  EXPECT_NE(err.find("mats.obj:13:"), std::string::npos) << err;
  EXPECT_NE(err.find("nonexistent"), std::string::npos) << err;
}

TEST(ObjLoad, LoadImagesOffSkipsTextures) {
  const std::string dir = temp_dir("obj-noimg");
  write_text(dir + "/m.mtl", "newmtl a\nKd 0.5 0.5 0.5\nmap_Kd -s 2 2 missing.png\n");
  LoadOptions opts;
  opts.load_images = false;
  testing::internal::CaptureStderr();
  const TexturedMesh m = load_obj(
      write_text(dir + "/n.obj", "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n"),
      opts);
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  ASSERT_EQ(m.materials.size(), 1u);
  EXPECT_EQ(m.materials[0].base_color_image, kNone);
  EXPECT_FLOAT_EQ(m.materials[0].uv_transform.scale[0], 2.f);
  EXPECT_TRUE(m.images.empty());
}

TEST(ObjLoad, TinyobjloaderWarningsAreSurfaced) {
  const std::string dir = temp_dir("obj-warn");
  write_text(dir + "/dtr.mtl", "newmtl both\nKd 1 1 1\nd 0.5\nTr 0.9\n");
  testing::internal::CaptureStderr();
  const TexturedMesh m = load_obj(write_text(
      dir + "/w.obj", "mtllib dtr.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl both\nf 1 2 3\n"));
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("dtr.mtl"), std::string::npos) << err;
  EXPECT_NE(err.find("Both `d` and `Tr`"), std::string::npos) << err;
  EXPECT_FLOAT_EQ(m.materials[0].base_color[3], 0.5f) << "d wins over Tr";
}

// ---------------------------------------------------------------------------------------------
// Errors

TEST(ObjErrors, MissingFileIsIOError) {
  const std::string path = temp_dir("obj-missing") + "/nothere.obj";
  const std::string msg = message_of<IOError>([&] { load_obj(path); });
  EXPECT_NE(msg.find("nothere.obj"), std::string::npos) << msg;
}

TEST(ObjErrors, BinaryFileIsInvalidInput) {
  const std::string dir = temp_dir("obj-binary");
  const std::string path = dir + "/image.obj";
  write_bytes(path, read_bytes(corpus_mesh("keenan-crane/spot/spot_texture.png")));
  const std::string msg = message_of<InvalidInputError>([&] { load_obj(path); });
  EXPECT_NE(msg.find("image.obj"), std::string::npos) << msg;
  EXPECT_NE(msg.find("binary"), std::string::npos) << msg;
}

TEST(ObjErrors, GarbageTextIsInvalidInput) {
  const std::string dir = temp_dir("obj-garbage");
  const std::string path =
      write_text(dir + "/notes.obj", "# shopping list\nmilk and eggs\nbread 2\n");
  const std::string msg = message_of<InvalidInputError>([&] { load_obj(path); });
  EXPECT_NE(msg.find("notes.obj"), std::string::npos) << msg;
  EXPECT_NE(msg.find("no faces"), std::string::npos) << msg;
  EXPECT_NE(msg.find("line 2"), std::string::npos) << msg;

  const std::string bad_number =
      write_text(dir + "/num.obj", "v 0 0 0\nv 1 zero 0\nv 0 1 0\nf 1 2 3\n");
  const std::string msg2 = message_of<InvalidInputError>([&] { load_obj(bad_number); });
  EXPECT_NE(msg2.find("num.obj:2:"), std::string::npos) << msg2;
  EXPECT_NE(msg2.find("'zero'"), std::string::npos) << msg2;

  const std::string bad_corner =
      write_text(dir + "/corner.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n");
  const std::string msg3 = message_of<InvalidInputError>([&] { load_obj(bad_corner); });
  EXPECT_NE(msg3.find("corner.obj:4:"), std::string::npos) << msg3;
}

TEST(ObjErrors, TruncatedFileIsInvalidInputWithTheLine) {
  const std::string dir = temp_dir("obj-truncated");
  const std::vector<uint8_t> spot = read_bytes(corpus_mesh("keenan-crane/spot/spot_textured.obj"));
  const std::string text(spot.begin(), spot.end());
  auto line_of = [&](size_t offset) {
    return std::count(text.begin(), text.begin() + offset, '\n') + 1;
  };

  // Cut right after the first '/' of the last face line: "f 12/" is an empty texcoord index.
  const size_t last_face = text.rfind("\nf ") + 1;
  const size_t cut1 = text.find('/', last_face) + 1;
  const std::string a = dir + "/cut_face.obj";
  write_bytes(a, std::vector<uint8_t>(spot.begin(), spot.begin() + cut1));
  const std::string msg1 = message_of<InvalidInputError>([&] { load_obj(a); });
  EXPECT_NE(msg1.find("cut_face.obj:" + std::to_string(line_of(cut1)) + ":"), std::string::npos)
      << msg1;

  // Cut after two corners of a face in the middle: a face with 2 corners.
  const size_t mid_face = text.find("\nf ", text.size() / 2) + 1;
  const size_t cut2 = text.find(' ', text.find(' ', mid_face + 2) + 1);
  const std::string b = dir + "/cut_corners.obj";
  write_bytes(b, std::vector<uint8_t>(spot.begin(), spot.begin() + cut2));
  const std::string msg2 = message_of<InvalidInputError>([&] { load_obj(b); });
  EXPECT_NE(msg2.find("cut_corners.obj:" + std::to_string(line_of(cut2)) + ":"), std::string::npos)
      << msg2;
  EXPECT_NE(msg2.find("2 corners"), std::string::npos) << msg2;

  // Cut inside the vertex list: a vertex with two numbers.
  const size_t v100 = text.find("\nv ", 3000) + 1;
  const size_t cut3 = text.find(' ', text.find(' ', v100 + 2) + 1);
  const std::string c = dir + "/cut_vertex.obj";
  write_bytes(c, std::vector<uint8_t>(spot.begin(), spot.begin() + cut3));
  const std::string msg3 = message_of<InvalidInputError>([&] { load_obj(c); });
  EXPECT_NE(msg3.find("cut_vertex.obj:" + std::to_string(line_of(cut3)) + ":"), std::string::npos)
      << msg3;
  EXPECT_NE(msg3.find("2 numbers"), std::string::npos) << msg3;

  // Cut before the first face: no faces at all.
  const size_t first_face = text.find("\nf ");
  const std::string d = dir + "/cut_before_faces.obj";
  write_bytes(d, std::vector<uint8_t>(spot.begin(), spot.begin() + first_face + 1));
  const std::string msg4 = message_of<InvalidInputError>([&] { load_obj(d); });
  EXPECT_NE(msg4.find("cut_before_faces.obj: no faces"), std::string::npos) << msg4;
}

TEST(ObjErrors, FaceIndexOutOfRangeNamesTheLine) {
  const std::string dir = temp_dir("obj-range");
  const std::string head = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\n";
  struct Case {
    const char* name;
    const char* face;
    const char* expect;
  } cases[] = {
      {"past_end", "f 1 2 4\n", "vertex 4 but the file has only 3 vertices"},
      {"negative", "f 1 2 -4\n", "relative vertex index -4"},
      {"uv_past_end", "f 1/1 2/2 3/1\n", "texture coordinate 2 but the file has only 1"},
      {"zero", "f 0 1 2\n", "index 0"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = write_text(dir + "/" + c.name + ".obj", head + c.face);
    const std::string msg = message_of<InvalidInputError>([&] { load_obj(path); });
    EXPECT_NE(msg.find(std::string(c.name) + ".obj:5:"), std::string::npos) << msg;
    EXPECT_NE(msg.find(c.expect), std::string::npos) << msg;
  }
  // A forward reference is fine when the vertex is defined later in the file.
  const TexturedMesh m =
      load_obj(write_text(dir + "/forward.obj", "f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"));
  EXPECT_EQ(m.faces, (std::vector<int32_t>{0, 1, 2}));
}

TEST(ObjErrors, NonFiniteCoordinatesAreInvalidInput) {
  const std::string dir = temp_dir("obj-nonfinite");
  const char* bad[] = {"v nan 0 0\n", "v 0 inf 0\n", "v 0 0 1e999\n", "v 0 0 -1e39\n"};
  int i = 0;
  for (const char* v : bad) {
    SCOPED_TRACE(v);
    const std::string name = "nf" + std::to_string(i++) + ".obj";
    const std::string path =
        write_text(dir + "/" + name, std::string("v 0 0 0\nv 1 0 0\n") + v + "f 1 2 3\n");
    const std::string msg = message_of<InvalidInputError>([&] { load_obj(path); });
    EXPECT_NE(msg.find(name + ":3:"), std::string::npos) << msg;
    EXPECT_NE(msg.find("non-finite"), std::string::npos) << msg;
  }
  const std::string uv =
      write_text(dir + "/uv.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 nan\nf 1/1 2/1 3/1\n");
  const std::string msg = message_of<InvalidInputError>([&] { load_obj(uv); });
  EXPECT_NE(msg.find("uv.obj:4:"), std::string::npos) << msg;
  // Underflow is not an error: it reads as zero.
  const TexturedMesh m =
      load_obj(write_text(dir + "/tiny.obj", "v 1e-999 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"));
  EXPECT_EQ(m.positions[0], 0.f);
}

TEST(ObjErrors, MissingTextureThrowsOrWarns) {
  const std::string dir = temp_dir("obj-notex");
  write_png(dir + "/ok.png");
  write_text(dir + "/t.mtl",
             "newmtl good\nmap_Kd ok.png\n"
             "newmtl lost\nKd 1 0 0\nmap_Kd textures/gone.png\n");
  const std::string obj = write_text(
      dir + "/t.obj",
      "mtllib t.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl good\nf 1 2 3\nusemtl lost\nf 1 3 2\n");
  const std::string msg = message_of<IOError>([&] { load_obj(obj); });
  EXPECT_NE(msg.find("t.mtl:5:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'lost'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("textures/gone.png"), std::string::npos) << msg;
  EXPECT_NE(msg.find("t.obj"), std::string::npos) << msg;

  LoadOptions lenient;
  lenient.require_images = false;
  testing::internal::CaptureStderr();
  const TexturedMesh m = load_obj(obj, lenient);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(count_lines(err), 1) << err;
  EXPECT_NE(err.find("gone.png"), std::string::npos) << err;
  EXPECT_NE(err.find("'lost'"), std::string::npos) << err;
  ASSERT_EQ(m.materials.size(), 2u);
  EXPECT_EQ(m.materials[0].base_color_image, 0);
  EXPECT_EQ(m.materials[1].base_color_image, kNone);
  EXPECT_FLOAT_EQ(m.materials[1].base_color[0], 1.f);
  EXPECT_FLOAT_EQ(m.materials[1].base_color[1], 0.f);
  EXPECT_EQ(m.images.size(), 1u);
}

TEST(ObjErrors, UnusedMaterialWithMissingTextureOnlyWarns) {
  const std::string dir = temp_dir("obj-unused");
  write_text(dir + "/u.mtl", "newmtl used\nKd 1 1 1\nnewmtl unused\nmap_Kd nothere.jpg\n");
  testing::internal::CaptureStderr();
  const TexturedMesh m = load_obj(write_text(
      dir + "/u.obj", "mtllib u.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl used\nf 1 2 3\n"));
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(m.materials.size(), 2u);
  EXPECT_EQ(m.materials[1].base_color_image, kNone);
  EXPECT_NE(err.find("nothere.jpg"), std::string::npos) << err;
}

TEST(ObjErrors, UndecodableTextureIsInvalidInput) {
  const std::string dir = temp_dir("obj-badtex");
  write_text(dir + "/broken.png", "this is not a png");
  write_text(dir + "/b.mtl", "newmtl skin\nmap_Kd broken.png\n");
  const std::string obj =
      write_text(dir + "/b.obj", "mtllib b.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl skin\nf 1 2 3\n");
  const std::string msg = message_of<InvalidInputError>([&] { load_obj(obj); });
  EXPECT_NE(msg.find("b.mtl:2:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'skin'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("broken.png"), std::string::npos) << msg;
}

TEST(ObjErrors, MissingMtlThrowsWhenTexturesAreRequiredElseWarns) {
  const std::string dir = temp_dir("obj-nomtl");
  const std::string obj = write_text(
      dir + "/lonely.obj", "mtllib lonely.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl skin\nf 1 2 3\n");
  const std::string msg = message_of<IOError>([&] { load_obj(obj); });
  EXPECT_NE(msg.find("lonely.obj:1:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("lonely.mtl"), std::string::npos) << msg;

  LoadOptions lenient;
  lenient.require_images = false;
  testing::internal::CaptureStderr();
  const TexturedMesh m = load_obj(obj, lenient);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_TRUE(m.materials.empty());
  EXPECT_EQ(m.face_materials, (std::vector<int32_t>{kNone}));
  EXPECT_EQ(count_lines(err), 1) << err;
  EXPECT_NE(err.find("lonely.mtl"), std::string::npos) << err;

  // Without any usemtl the library does not matter: a warning even with the default options.
  testing::internal::CaptureStderr();
  const TexturedMesh g = load_obj(
      write_text(dir + "/geo.obj", "mtllib gone.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"));
  const std::string err2 = testing::internal::GetCapturedStderr();
  EXPECT_EQ(g.num_faces(), 1);
  EXPECT_NE(err2.find("gone.mtl"), std::string::npos) << err2;
}

TEST(ObjErrors, DegenerateAndHugePolygonsAreRejected) {
  const std::string dir = temp_dir("obj-poly");
  const std::string two =
      write_text(dir + "/two.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\nf 1 2 3\n");
  const std::string msg = message_of<InvalidInputError>([&] { load_obj(two); });
  EXPECT_NE(msg.find("two.obj:4:"), std::string::npos) << msg;

  std::string big;
  for (int i = 0; i < 300; ++i)
    big += "v " + std::to_string(i) + " " + std::to_string(i % 7) + " 0\n";
  big += "f";
  for (int i = 1; i <= 300; ++i) big += " " + std::to_string(i);
  big += "\n";
  const std::string path = write_text(dir + "/big.obj", big);
  const std::string msg2 = message_of<InvalidInputError>([&] { load_obj(path); });
  EXPECT_NE(msg2.find("big.obj:301:"), std::string::npos) << msg2;
  EXPECT_NE(msg2.find("300 corners"), std::string::npos) << msg2;
}

TEST(ObjErrors, MangledFilesNeverCrash) {
  // Truncations and byte substitutions of a small textured quad mesh: every outcome is either a
  // valid mesh or a texsal::Error.
  const std::string dir = temp_dir("obj-mangle");
  write_png(dir + "/q.png");
  write_text(dir + "/q.mtl", "newmtl q\nKd 1 1 1\nmap_Kd -s 2 2 q.png\n");
  const std::string good =
      "mtllib q.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 0.5 1 \nvt 0 0\nvt 1 0\nvt 1 1\n"
      "vt 0 1\nvn 0 0 1\nusemtl q\nf 1/1/1 2/2/1 3/3/1 4/4/1\nf -5/-4 -4/-3 -1/-1\nf 3/3 4/4 5/1\n";
  const char subst[] = {'/', '-', '\n', '0', '#', '\0', '\\'};
  int loaded = 0, rejected = 0;
  testing::internal::CaptureStderr();
  for (size_t i = 0; i < good.size(); ++i) {
    std::vector<std::string> variants = {good.substr(0, i)};
    for (const char c : subst) {
      std::string v = good;
      v[i] = c;
      variants.push_back(v);
    }
    for (const std::string& v : variants) {
      const std::string path = dir + "/m.obj";
      write_text(path, v);
      try {
        const TexturedMesh m = load_obj(path);
        validate(m);
        ++loaded;
      } catch (const Error&) {
        ++rejected;
      } catch (const std::exception& e) {
        ADD_FAILURE() << "non-texsal exception " << e.what() << " for variant:\n" << v;
      }
    }
  }
  testing::internal::GetCapturedStderr();
  EXPECT_GT(loaded, 0);
  EXPECT_GT(rejected, 0);
}

// ---------------------------------------------------------------------------------------------
// Save

TEST(ObjSave, RoundTripSpot) {
  const std::string src = corpus_mesh("keenan-crane/spot/spot_textured.obj");
  const TexturedMesh a = load_obj(src);
  const std::string dir = temp_dir("obj-save-spot") + "/out";
  save_obj(a, dir + "/spot_copy.obj");
  EXPECT_EQ(test::list_dir(dir),
            (std::vector<std::string>{"spot_copy.mtl", "spot_copy.obj", "spot_texture.png"}))
      << "no temporary files are left behind";
  EXPECT_EQ(read_bytes(dir + "/spot_texture.png"),
            read_bytes(corpus_mesh("keenan-crane/spot/spot_texture.png")))
      << "the original image bytes are copied, not re-encoded";
  const std::string obj_text = read_text(dir + "/spot_copy.obj");
  EXPECT_NE(obj_text.find("mtllib spot_copy.mtl\n"), std::string::npos);
  EXPECT_NE(obj_text.find("usemtl spot\n"), std::string::npos);
  EXPECT_NE(read_text(dir + "/spot_copy.mtl").find("map_Kd spot_texture.png"), std::string::npos);

  testing::internal::CaptureStderr();
  const TexturedMesh b = load_obj(dir + "/spot_copy.obj");
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  expect_same_mesh(a, b);
  EXPECT_EQ(b.images[0].name, "spot_texture.png");
}

TEST(ObjSave, RoundTripMultiMaterialPolygonMesh) {
  // dafTruck: quads and n-gons, 5 materials sharing one JPEG.
  const TexturedMesh a = load_obj(corpus_mesh("sweethome3d/dafTruck/dafTruck.obj"));
  const std::string dir = temp_dir("obj-save-truck");
  save_obj(a, dir + "/truck.obj");
  EXPECT_EQ(test::list_dir(dir),
            (std::vector<std::string>{"DAF_XF.jpg", "truck.mtl", "truck.obj"}));
  const TexturedMesh b = load_obj(dir + "/truck.obj");
  expect_same_mesh(a, b);
  EXPECT_EQ(b.num_faces(), 5516);
  EXPECT_EQ(b.images[0].mime_type, "image/jpeg");
}

TEST(ObjSave, RoundTripProceduralMeshWithColoursTransformsAndNoMaterialRuns) {
  TexturedMesh a = test::cube();
  a.colors.resize(a.positions.size());
  for (size_t i = 0; i < a.colors.size(); ++i) a.colors[i] = static_cast<float>(i % 5) / 4.f;
  // Two generated images (no encoded bytes, both named "generated"): re-encoded as PNG,
  // deduplicated.
  a.images.push_back(
      test::make_image(3, 2, [](int x, int y) { return static_cast<unsigned>(x * 80 + y); }));
  a.images.push_back(
      test::make_image(2, 3, [](int x, int y) { return static_cast<unsigned>((y << 16) | x); }));
  a.materials[0].base_color_image = 0;
  a.materials[0].base_color = {0.25f, 0.5f, 0.75f, 0.5f};
  Material clamped;
  clamped.name = "clamped";
  clamped.base_color_image = 1;
  clamped.wrap_u = clamped.wrap_v = WrapMode::kClampToEdge;
  clamped.uv_transform.offset = {0.125f, -0.25f};
  clamped.uv_transform.scale = {2.f, 0.5f};
  a.materials.push_back(clamped);
  Material plain;
  plain.name = "plain";
  a.materials.push_back(plain);
  a.face_materials = {0, 0, kNone, kNone, 1, 1, 2, kNone, 0, 1, kNone, 2};
  const std::string dir = temp_dir("obj-save-proc");
  save_obj(a, dir + "/box.obj");
  EXPECT_EQ(test::list_dir(dir),
            (std::vector<std::string>{"box.mtl", "box.obj", "generated.png", "generated_1.png"}));

  testing::internal::CaptureStderr();
  const TexturedMesh b = load_obj(dir + "/box.obj");
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "")
      << "the no-material marker reads back silently";
  expect_same_mesh(a, b);
  EXPECT_EQ(b.images[1].name, "generated_1.png");
}

TEST(ObjSave, MaterialNamesAreMadeSafeAndUnique) {
  TexturedMesh a = test::cube();
  a.materials[0].name = "my material";
  a.materials.push_back(a.materials[0]);
  a.materials.push_back(Material{});  // no name
  a.face_materials = {0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2};
  const std::string dir = temp_dir("obj-save-names");
  save_obj(a, dir + "/n.obj");
  const TexturedMesh b = load_obj(dir + "/n.obj");
  ASSERT_EQ(b.materials.size(), 3u);
  EXPECT_EQ(b.materials[0].name, "my_material");
  EXPECT_EQ(b.materials[1].name, "my_material_1");
  EXPECT_EQ(b.materials[2].name, "material_2");
  EXPECT_EQ(b.face_materials, a.face_materials);
}

TEST(ObjSave, InvalidMeshThrowsAndWritesNothing) {
  TexturedMesh bad = test::tetrahedron();
  bad.faces[5] = 17;
  const std::string dir = temp_dir("obj-save-bad");
  EXPECT_THROW(save_obj(bad, dir + "/bad.obj"), InvalidInputError);
  EXPECT_TRUE(test::list_dir(dir).empty());
  // A mesh without materials writes no MTL.
  save_obj(test::tetrahedron(), dir + "/tet.obj");
  EXPECT_EQ(test::list_dir(dir), (std::vector<std::string>{"tet.obj"}));
  const TexturedMesh t = load_obj(dir + "/tet.obj");
  EXPECT_EQ(t.faces, test::tetrahedron().faces);
}

}  // namespace
}  // namespace texsal
