#include "texsal/mesh/gltf_io.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "support/test_helpers.h"
#include "texsal/mesh/atomic_file.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/image.h"

namespace texsal {
namespace {

namespace fs = std::filesystem;
using test::corpus_mesh;
using test::temp_dir;
using test::write_text;

constexpr int kFloat = 5126, kU8 = 5121, kU16 = 5123, kU32 = 5125;

// ---- helpers
// -------------------------------------------------------------------------------------

std::string base64(const std::vector<uint8_t>& bytes) {
  static const char* kChars = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const uint32_t n = (uint32_t{bytes[i]} << 16) |
                       (i + 1 < bytes.size() ? uint32_t{bytes[i + 1]} << 8 : 0) |
                       (i + 2 < bytes.size() ? uint32_t{bytes[i + 2]} : 0);
    out += kChars[(n >> 18) & 63];
    out += kChars[(n >> 12) & 63];
    out += i + 1 < bytes.size() ? kChars[(n >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? kChars[n & 63] : '=';
  }
  return out;
}

std::string join(const std::vector<std::string>& parts) {
  std::string out;
  for (size_t i = 0; i < parts.size(); ++i) out += (i ? "," : "") + parts[i];
  return out;
}

/// Builds a small glTF whose one buffer is a data URI (or the BIN chunk of a GLB). The caller
/// writes "meshes", "nodes", "scenes", "materials", ... as a JSON fragment.
struct GltfBuilder {
  std::vector<uint8_t> bin;
  std::vector<std::string> views, accessors;

  int view(const void* data, size_t size, int stride = 0) {
    while (bin.size() % 4 != 0) bin.push_back(0);
    const size_t offset = bin.size();
    bin.insert(bin.end(), static_cast<const uint8_t*>(data),
               static_cast<const uint8_t*>(data) + size);
    views.push_back("{\"buffer\":0,\"byteOffset\":" + std::to_string(offset) +
                    ",\"byteLength\":" + std::to_string(size) +
                    (stride ? ",\"byteStride\":" + std::to_string(stride) : "") + "}");
    return static_cast<int>(views.size()) - 1;
  }
  template <typename T>
  int view(const std::vector<T>& v, int stride = 0) {
    return view(v.data(), v.size() * sizeof(T), stride);
  }
  int accessor(int view_index, int component_type, size_t count, const std::string& type,
               const std::string& extra = "") {
    accessors.push_back(
        "{" + (view_index >= 0 ? "\"bufferView\":" + std::to_string(view_index) + "," : "") +
        "\"componentType\":" + std::to_string(component_type) +
        ",\"count\":" + std::to_string(count) + ",\"type\":\"" + type + "\"" + extra + "}");
    return static_cast<int>(accessors.size()) - 1;
  }
  int floats(const std::vector<float>& v, const std::string& type, int per) {
    return accessor(view(v), kFloat, v.size() / per, type);
  }
  std::string json(const std::string& rest, bool glb = false) const {
    const std::string uri =
        glb ? "" : ",\"uri\":\"data:application/octet-stream;base64," + base64(bin) + "\"";
    return "{\"asset\":{\"version\":\"2.0\"},\"buffers\":[{\"byteLength\":" +
           std::to_string(bin.size()) + uri + "}],\"bufferViews\":[" + join(views) +
           "],\"accessors\":[" + join(accessors) + "]" + (rest.empty() ? "" : "," + rest) + "}";
  }
  std::string write(const std::string& path, const std::string& rest) const {
    return write_text(path, json(rest));
  }
};

std::vector<uint8_t> make_glb(std::string json, std::vector<uint8_t> bin) {
  while (json.size() % 4 != 0) json += ' ';
  while (bin.size() % 4 != 0) bin.push_back(0);
  std::vector<uint8_t> out;
  auto u32 = [&](uint32_t v) {
    for (int k = 0; k < 4; ++k) out.push_back(static_cast<uint8_t>(v >> (8 * k)));
  };
  out.insert(out.end(), {'g', 'l', 'T', 'F'});
  u32(2);
  u32(static_cast<uint32_t>(12 + 8 + json.size() + (bin.empty() ? 0 : 8 + bin.size())));
  u32(static_cast<uint32_t>(json.size()));
  u32(0x4E4F534A);
  out.insert(out.end(), json.begin(), json.end());
  if (!bin.empty()) {
    u32(static_cast<uint32_t>(bin.size()));
    u32(0x004E4942);
    out.insert(out.end(), bin.begin(), bin.end());
  }
  return out;
}

std::string write_bytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
  return path;
}

/// Mesh object: one triangle (0,0,0) (1,0,0) (0,1,0), normal +z, with TEXCOORD_0 (0,0) (1,0) (0,1).
/// `primitive_extra` is appended inside the primitive object (e.g. ",\"material\":0").
std::string triangle_mesh(GltfBuilder& b, const std::string& primitive_extra = "") {
  const int pos = b.floats({0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3", 3);
  const int uv = b.floats({0.f, 0.f, 1.f, 0.f, 0.f, 1.f}, "VEC2", 2);
  return "{\"primitives\":[{\"attributes\":{\"POSITION\":" + std::to_string(pos) +
         ",\"TEXCOORD_0\":" + std::to_string(uv) + "}" + primitive_extra + "}]}";
}
/// "meshes":[triangle_mesh]
std::string one_triangle(GltfBuilder& b, const std::string& primitive_extra = "") {
  return "\"meshes\":[" + triangle_mesh(b, primitive_extra) + "]";
}

Eigen::Vector3d face_normal(const TexturedMesh& m, int f) {
  const Eigen::Vector3d a = m.position(m.face_vertex(f, 0)).cast<double>();
  const Eigen::Vector3d b = m.position(m.face_vertex(f, 1)).cast<double>();
  const Eigen::Vector3d c = m.position(m.face_vertex(f, 2)).cast<double>();
  return (b - a).cross(c - a);
}

Eigen::Vector3f corner_position(const TexturedMesh& m, int f, int c) {
  return m.position(m.face_vertex(f, c));
}

/// The texel texsal's convention (texture/sampling.h) puts at uv: column floor(u W), row floor((1 -
/// v) H).
const uint8_t* texel_v_up(const Image& img, float u, float v) {
  const int x = std::clamp(static_cast<int>(std::floor(u * img.width)), 0, img.width - 1);
  const int y = std::clamp(static_cast<int>(std::floor((1.f - v) * img.height)), 0, img.height - 1);
  return img.pixel(x, y);
}

/// texture/sampling.cpp's apply_uv_transform (v-up): uv' = offset + [[c, -s], [s, c]] (scale * uv).
Eigen::Vector2d texsal_transform(const UvTransform& t, Eigen::Vector2d uv) {
  const double c = std::cos(t.rotation), s = std::sin(t.rotation);
  const double su = t.scale[0] * uv.x(), sv = t.scale[1] * uv.y();
  return {t.offset[0] + c * su - s * sv, t.offset[1] + s * su + c * sv};
}

/// KHR_texture_transform on glTF's v-down coordinates, as the spec's example and viewers apply it.
Eigen::Vector2d gltf_transform(double ox, double oy, double r, double sx, double sy,
                               Eigen::Vector2d uv) {
  const double c = std::cos(r), s = std::sin(r);
  const double su = sx * uv.x(), sv = sy * uv.y();
  return {ox + c * su + s * sv, oy - s * su + c * sv};
}

int find_material(const TexturedMesh& m, const std::string& name) {
  for (size_t i = 0; i < m.materials.size(); ++i) {
    if (m.materials[i].name == name) return static_cast<int>(i);
  }
  return kNone;
}

std::pair<Eigen::Vector2f, Eigen::Vector2f> uv_range(const TexturedMesh& m) {
  Eigen::Vector2f lo(1e30f, 1e30f), hi(-1e30f, -1e30f);
  for (int t = 0; t < m.num_uvs(); ++t) {
    const Eigen::Vector2f uv(m.uvs[2 * t], m.uvs[2 * t + 1]);
    lo = lo.cwiseMin(uv);
    hi = hi.cwiseMax(uv);
  }
  return {lo, hi};
}

/// Same faces in the same order: corner positions exactly, corner UVs within uv_tol, materials by
/// name.
void expect_same_faces(const TexturedMesh& a, const TexturedMesh& b, float uv_tol) {
  ASSERT_EQ(a.num_faces(), b.num_faces());
  int bad_pos = 0, bad_uv = 0, bad_mat = 0;
  float max_uv = 0.f;
  for (int f = 0; f < a.num_faces(); ++f) {
    for (int c = 0; c < 3; ++c) {
      if (corner_position(a, f, c) != corner_position(b, f, c)) ++bad_pos;
      const bool ha = !a.face_uvs.empty() && a.face_uvs[3 * f + c] != kNone;
      const bool hb = !b.face_uvs.empty() && b.face_uvs[3 * f + c] != kNone;
      if (ha != hb) {
        ++bad_uv;
      } else if (ha) {
        const float d = (a.corner_uv(f, c) - b.corner_uv(f, c)).cwiseAbs().maxCoeff();
        max_uv = std::max(max_uv, d);
        if (d > uv_tol) ++bad_uv;
      }
    }
    // Faces without material in `a` come back from a GLB with the "default" material.
    const Material* ma = a.face_material(f);
    const Material* mb = b.face_material(f);
    const std::string na = ma ? ma->name : "default", nb = mb ? mb->name : "default";
    if (na != nb) ++bad_mat;
  }
  EXPECT_EQ(bad_pos, 0);
  EXPECT_EQ(bad_uv, 0) << "max corner UV difference " << max_uv;
  EXPECT_EQ(bad_mat, 0);
}

void expect_same_material(const Material& a, const Material& b, float tol) {
  EXPECT_EQ(a.name, b.name);
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(a.base_color[k], b.base_color[k], tol) << a.name;
  EXPECT_EQ(a.wrap_u, b.wrap_u) << a.name;
  EXPECT_EQ(a.wrap_v, b.wrap_v) << a.name;
  EXPECT_EQ(a.base_color_image == kNone, b.base_color_image == kNone) << a.name;
  for (int k = 0; k < 2; ++k) {
    EXPECT_NEAR(a.uv_transform.offset[k], b.uv_transform.offset[k], tol) << a.name;
    EXPECT_NEAR(a.uv_transform.scale[k], b.uv_transform.scale[k], tol) << a.name;
  }
  EXPECT_NEAR(a.uv_transform.rotation, b.uv_transform.rotation, tol) << a.name;
}

void expect_same_image(const Image& a, const Image& b) {
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  EXPECT_EQ(a.channels, b.channels);
  EXPECT_TRUE(a.pixels == b.pixels) << a.name;
}

template <typename E>
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("wrong exception type: ") + e.what();
  }
  return "no exception";
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// ---- the sample assets
// ---------------------------------------------------------------------------

struct Asset {
  const char* path;
  int inst_tris;  // MANIFEST.txt "inst_tris": triangles with every mesh instance expanded
};
const Asset kAssets[] = {
    {"gltf-sample-assets/CesiumMan/CesiumMan.glb", 4672},
    {"gltf-sample-assets/Duck/Duck.glb", 4212},
    {"gltf-sample-assets/Duck/glTF/Duck.gltf", 4212},
    {"gltf-sample-assets/Fox/Fox.glb", 576},
    {"gltf-sample-assets/GlassVaseFlowers/GlassVaseFlowers.glb", 14036},
    {"gltf-sample-assets/IridescenceLamp/glTF/IridescenceLamp.gltf", 18866},
    {"gltf-sample-assets/SheenChair/glTF/SheenChair.gltf", 39936},
    {"gltf-sample-assets/ToyCar/glTF/ToyCar.gltf", 108936},
    {"derived/ToyCar_32868.glb", 32868},
};

TEST(GltfSampleAssets, ManifestListsExactlyTheseFilesAndCounts) {
  // manifest_meshes() takes the "inst_tris=N" of each glTF row's details.
  std::map<std::string, int> manifest;
  for (const test::ManifestMesh& m : test::manifest_meshes()) {
    const std::string ext = fs::path(m.path).extension().string();
    if (ext == ".glb" || ext == ".gltf") manifest[m.path] = static_cast<int>(m.faces);
  }
  ASSERT_EQ(manifest.size(), std::size(kAssets));
  for (const Asset& a : kAssets) {
    ASSERT_TRUE(manifest.count(a.path)) << a.path;
    EXPECT_EQ(manifest[a.path], a.inst_tris) << a.path;
  }
}

class GltfSampleAsset : public ::testing::TestWithParam<Asset> {};

TEST_P(GltfSampleAsset, LoadsWithManifestFaceCount) {
  const Asset& a = GetParam();
  const TexturedMesh m = load_gltf(corpus_mesh(a.path));
  EXPECT_EQ(m.num_faces(), a.inst_tris);
  EXPECT_NO_THROW(validate(m));
  EXPECT_EQ(m.source_path, corpus_mesh(a.path));
  // Every sample has TEXCOORD_0 on every primitive and a material on every primitive.
  ASSERT_EQ(m.face_uvs.size(), m.faces.size());
  EXPECT_EQ(std::count(m.face_uvs.begin(), m.face_uvs.end(), kNone), 0);
  EXPECT_EQ(m.num_uvs(), m.num_vertices());  // one UV per glTF vertex
  ASSERT_EQ(m.face_materials.size(), static_cast<size_t>(m.num_faces()));
  EXPECT_EQ(std::count(m.face_materials.begin(), m.face_materials.end(), kNone), 0);
  EXPECT_EQ(find_material(m, "default"), kNone);
  EXPECT_GE(m.images.size(), 1u);
  EXPECT_TRUE(m.colors.empty());
}

std::string asset_test_name(const ::testing::TestParamInfo<Asset>& param) {
  std::string name = fs::path(param.param.path).filename().string();
  for (char& c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  return name;
}

INSTANTIATE_TEST_SUITE_P(All, GltfSampleAsset, ::testing::ValuesIn(kAssets), asset_test_name);

TEST(GltfSampleAssets, DuckGlbAndGltfGiveIdenticalMeshes) {
  const TexturedMesh glb = load_gltf(corpus_mesh("gltf-sample-assets/Duck/Duck.glb"));
  const TexturedMesh gltf = load_gltf(corpus_mesh("gltf-sample-assets/Duck/glTF/Duck.gltf"));
  EXPECT_EQ(glb.positions, gltf.positions);
  EXPECT_EQ(glb.faces, gltf.faces);
  EXPECT_EQ(glb.uvs, gltf.uvs);
  EXPECT_EQ(glb.face_uvs, gltf.face_uvs);
  EXPECT_EQ(glb.face_materials, gltf.face_materials);
  ASSERT_EQ(glb.materials.size(), 1u);
  ASSERT_EQ(gltf.materials.size(), 1u);
  expect_same_material(glb.materials[0], gltf.materials[0], 0.f);
  EXPECT_EQ(glb.materials[0].name, "blinn3-fx");
  ASSERT_EQ(glb.images.size(), 1u);
  ASSERT_EQ(gltf.images.size(), 1u);
  expect_same_image(glb.images[0], gltf.images[0]);
  EXPECT_EQ(glb.images[0].encoded, gltf.images[0].encoded);
}

TEST(GltfSampleAssets, DuckNodeMatrixIsApplied) {
  // Duck: node 0 (matrix = 0.01 * I) has child node 2 with mesh 0, whose POSITION accessor has
  // min (-69.2985, 9.92937, -61.3282) and max (96.1799, 163.97, 53.9252) (from the file's JSON).
  const TexturedMesh m = load_gltf(corpus_mesh("gltf-sample-assets/Duck/Duck.glb"));
  const auto [lo, hi] = bounding_box(m);
  const double s = 0.009999999776482582;
  const Eigen::Vector3d raw_lo(-69.29850006103516, 9.929369926452637, -61.32819747924805);
  const Eigen::Vector3d raw_hi(96.17990112304688, 163.97000122070312, 53.92519760131836);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(lo[k], s * raw_lo[k], 1e-6);
    EXPECT_NEAR(hi[k], s * raw_hi[k], 1e-6);
  }
}

TEST(GltfSampleAssets, ToyCarRotationAndScaleAreApplied) {
  // ToyCar nodes 0-2: rotation +90 deg about x, scale 1e-4; so (x, y, z) -> 1e-4 (x, -z, y).
  // Raw POSITION bounds of mesh 0..2 (JSON): x [-349.9509, 384.478271] (mesh 1),
  // y [-194.049515, 369.811523], z [-126.166245, 162.062759].
  const TexturedMesh m = load_gltf(corpus_mesh("gltf-sample-assets/ToyCar/glTF/ToyCar.gltf"));
  const auto [lo, hi] = bounding_box(m);
  EXPECT_NEAR(lo.x(), -349.9509e-4, 1e-6);
  EXPECT_NEAR(hi.x(), 384.478271e-4, 1e-6);
  EXPECT_NEAR(lo.y(), -162.062759e-4, 1e-6);
  EXPECT_NEAR(hi.y(), 126.166245e-4, 1e-6);
  EXPECT_NEAR(lo.z(), -369.811523e-4, 1e-6);
  EXPECT_NEAR(hi.z(), 369.811523e-4, 1e-6);
}

TEST(GltfSampleAssets, CesiumManIsSkinnedToAnUprightRestPose) {
  // The raw CesiumMan positions are z-up (z in [0, 1.50655], y in [-0.569137, 0.569137]). glTF says
  // to ignore a skinned mesh node's own transform; rest-pose skinning through the joints (which sit
  // under the Z_UP node) stands it up. Raw positions without the skin would leave it lying along z.
  const TexturedMesh m = load_gltf(corpus_mesh("gltf-sample-assets/CesiumMan/CesiumMan.glb"));
  const auto [lo, hi] = bounding_box(m);
  EXPECT_NEAR(lo.y(), 0.0, 1e-3);
  EXPECT_NEAR(hi.y(), 1.50655, 1e-3);
  EXPECT_NEAR(hi.x() - lo.x(), 2 * 0.569137, 1e-3);
  EXPECT_LT(hi.z() - lo.z(), 0.4);
}

TEST(GltfSampleAssets, GlassVaseFlowersExpandsTheInstancedMesh) {
  // Mesh 0 (flowers, 11454 indices = 3818 triangles) is used by nodes 0 and 2, 0.12 apart in x.
  const TexturedMesh m =
      load_gltf(corpus_mesh("gltf-sample-assets/GlassVaseFlowers/GlassVaseFlowers.glb"));
  ASSERT_EQ(m.num_faces(), 3818 + 3200 + 3818 + 3200);
  // Face order = node order: flowers1, glass, flowers2, glass.
  const int f2 = 3818 + 3200;
  int bad = 0;
  for (int f = 0; f < 3818; ++f) {
    for (int c = 0; c < 3; ++c) {
      const Eigen::Vector3f d = corner_position(m, f2 + f, c) - corner_position(m, f, c);
      if ((d - Eigen::Vector3f(0.12f, 0.f, 0.f)).norm() > 1e-6f) ++bad;
      if (m.face_vertex(f2 + f, c) == m.face_vertex(f, c))
        ++bad;  // instances do not share vertices
    }
  }
  EXPECT_EQ(bad, 0);
  EXPECT_EQ(m.materials[m.face_materials[0]].name, "Flowers");
  EXPECT_EQ(m.materials[m.face_materials[3818]].name, "GlassAlpha");
  EXPECT_EQ(m.materials[m.face_materials[f2]].name, "Flowers");
  EXPECT_EQ(m.materials[m.face_materials[f2 + 3818]].name, "GlassTransmission");
}

TEST(GltfSampleAssets, BaseColorImagesDecodedWithTheirSizes) {
  struct Expect {
    const char* path;
    std::vector<std::array<int, 2>> sizes;  // mesh.images in order
  };
  const std::vector<Expect> cases = {
      {"gltf-sample-assets/CesiumMan/CesiumMan.glb", {{1024, 1024}}},
      {"gltf-sample-assets/Duck/Duck.glb", {{512, 512}}},
      {"gltf-sample-assets/Fox/Fox.glb", {{1024, 1024}}},
      {"gltf-sample-assets/GlassVaseFlowers/GlassVaseFlowers.glb", {{1024, 1024}}},
      {"gltf-sample-assets/IridescenceLamp/glTF/IridescenceLamp.gltf", {{2048, 2048}}},
      {"gltf-sample-assets/SheenChair/glTF/SheenChair.gltf", {{512, 512}, {512, 512}, {1024, 512}}},
      {"gltf-sample-assets/ToyCar/glTF/ToyCar.gltf", {{1024, 1024}, {512, 512}}},
      {"derived/ToyCar_32868.glb", {{1024, 1024}, {512, 512}}},
  };
  for (const Expect& e : cases) {
    SCOPED_TRACE(e.path);
    const TexturedMesh m = load_gltf(corpus_mesh(e.path));
    ASSERT_EQ(m.images.size(), e.sizes.size());
    for (size_t i = 0; i < e.sizes.size(); ++i) {
      EXPECT_EQ(m.images[i].width, e.sizes[i][0]);
      EXPECT_EQ(m.images[i].height, e.sizes[i][1]);
      EXPECT_EQ(m.images[i].pixels.size(),
                static_cast<size_t>(m.images[i].width) * m.images[i].height * m.images[i].channels);
      EXPECT_FALSE(m.images[i].encoded.empty());
    }
  }
}

TEST(GltfSampleAssets, ImagesAreSharedAndKeepTheirFileBytes) {
  // IridescenceLamp: three materials, all with baseColorTexture 0 -> one shared image.
  const TexturedMesh lamp =
      load_gltf(corpus_mesh("gltf-sample-assets/IridescenceLamp/glTF/IridescenceLamp.gltf"));
  ASSERT_EQ(lamp.materials.size(), 3u);
  ASSERT_EQ(lamp.images.size(), 1u);
  for (const Material& mat : lamp.materials) EXPECT_EQ(mat.base_color_image, 0);
  const std::string png =
      corpus_mesh("gltf-sample-assets/IridescenceLamp/glTF/IridescenceLamp_BaseColor.png");
  EXPECT_EQ(lamp.images[0].encoded, read_file_bytes(png));
  EXPECT_EQ(lamp.images[0].mime_type, "image/png");
  EXPECT_EQ(fs::path(lamp.images[0].source_path), fs::absolute(png).lexically_normal());
  EXPECT_EQ(lamp.images[0].name, "IridescenceLamp_BaseColor.png");

  // SheenChair: the two fabric variants share chair_fabric_albedo.png ("./" in the URI).
  const TexturedMesh chair =
      load_gltf(corpus_mesh("gltf-sample-assets/SheenChair/glTF/SheenChair.gltf"));
  const int mango = find_material(chair, "fabric Mystere Mango Velvet");
  const int peacock = find_material(chair, "fabric Mystere Peacock Velvet");
  ASSERT_NE(mango, kNone);
  ASSERT_NE(peacock, kNone);
  EXPECT_EQ(chair.materials[mango].base_color_image, chair.materials[peacock].base_color_image);
  EXPECT_EQ(chair.images[chair.materials[mango].base_color_image].name, "chair_fabric_albedo.png");
  EXPECT_EQ(chair.materials[find_material(chair, "metal")].base_color_image, kNone);
  EXPECT_NEAR(chair.materials[mango].base_color[0], 0.883f, 1e-6f);
  EXPECT_NEAR(chair.materials[mango].base_color[1], 0.035f, 1e-6f);

  // Embedded (GLB buffer view) images: the encoded bytes are a JPEG/PNG, not a file.
  const TexturedMesh man = load_gltf(corpus_mesh("gltf-sample-assets/CesiumMan/CesiumMan.glb"));
  ASSERT_EQ(man.images.size(), 1u);
  EXPECT_EQ(man.images[0].mime_type, "image/jpeg");
  EXPECT_TRUE(man.images[0].source_path.empty());
}

TEST(GltfSampleAssets, TexCoordsAreFlippedToVUp) {
  // CesiumMan TEXCOORD_0 accessor: min (0.01407939, 0.00844598), max (0.99080598, 0.98802990) in
  // glTF's v-down convention; texsal stores v = 1 - v_gltf. (The range is not symmetric, so a
  // missing flip would show.)
  const TexturedMesh man = load_gltf(corpus_mesh("gltf-sample-assets/CesiumMan/CesiumMan.glb"));
  const auto [lo, hi] = uv_range(man);
  EXPECT_NEAR(lo.x(), 0.014079390093684196, 1e-6);
  EXPECT_NEAR(hi.x(), 0.990805983543396, 1e-6);
  EXPECT_NEAR(lo.y(), 1.0 - 0.9880298972129822, 1e-6);
  EXPECT_NEAR(hi.y(), 1.0 - 0.008445978164672852, 1e-6);
}

TEST(GltfSampleAssets, SheenChairTextureTransformSamplesTheSameTexels) {
  // "wood Brown": KHR_texture_transform offset (-0.8635584, 1.12502563), rotation 0.08726647,
  // scale (3, 3), defined on v-down UVs. texsal keeps the UVs and stores the conjugate transform.
  const TexturedMesh m =
      load_gltf(corpus_mesh("gltf-sample-assets/SheenChair/glTF/SheenChair.gltf"));
  const double ox = -0.8635584, oy = 1.12502563, r = 0.08726647, s = 3.0;
  const int wood = find_material(m, "wood Brown");
  ASSERT_NE(wood, kNone);
  const UvTransform& t = m.materials[wood].uv_transform;
  EXPECT_NEAR(t.offset[0], ox + std::sin(r) * s, 1e-6);
  EXPECT_NEAR(t.offset[1], 1.0 - oy - std::cos(r) * s, 1e-6);
  EXPECT_NEAR(t.rotation, r, 1e-7);
  EXPECT_NEAR(t.scale[0], 3.f, 0.f);
  EXPECT_NEAR(t.scale[1], 3.f, 0.f);

  // For every corner of the wood faces: texsal's transform of the stored (v-up) UV, read back in
  // v-down, equals glTF's transform of the file's UV.
  int corners = 0;
  double max_err = 0.0;
  for (int f = 0; f < m.num_faces(); ++f) {
    if (m.face_materials[f] != wood) continue;
    for (int c = 0; c < 3; ++c) {
      const Eigen::Vector2d uv = m.corner_uv(f, c).cast<double>();
      const Eigen::Vector2d file_uv(uv.x(), 1.0 - uv.y());
      const Eigen::Vector2d want = gltf_transform(ox, oy, r, s, s, file_uv);
      const Eigen::Vector2d got = texsal_transform(t, uv);
      max_err =
          std::max(max_err, (Eigen::Vector2d(got.x(), 1.0 - got.y()) - want).cwiseAbs().maxCoeff());
      ++corners;
    }
  }
  EXPECT_EQ(corners, 29376);  // mesh 1 (wood) has 29376 indices, one per corner
  EXPECT_LT(max_err, 1e-5);

  // The fabric: offset (-3, 3), scale 7, no rotation -> texsal offset (-3, 1 - 3 - 7).
  const UvTransform& fabric =
      m.materials[find_material(m, "fabric Mystere Mango Velvet")].uv_transform;
  EXPECT_NEAR(fabric.offset[0], -3.f, 1e-6f);
  EXPECT_NEAR(fabric.offset[1], -9.f, 1e-6f);
  EXPECT_EQ(fabric.rotation, 0.f);
  // The label has an empty KHR_texture_transform: identity.
  EXPECT_TRUE(m.materials[find_material(m, "label")].uv_transform.is_identity());
}

// ---- small hand-written files
// --------------------------------------------------------------------

TEST(GltfLoad, TrsAndMatrixTransformsCompose) {
  GltfBuilder b;
  const std::string meshes = one_triangle(b);
  // Node 0: matrix = scale 10 (column-major) with child node 1: T (1,2,3) R (90 deg about z) S 2.
  const std::string rest =
      meshes +
      R"(,"nodes":[{"matrix":[10,0,0,0, 0,10,0,0, 0,0,10,0, 0,0,0,1],"children":[1]},
                   {"mesh":0,"translation":[1,2,3],"rotation":[0,0,0.70710678118,0.70710678118],"scale":[2,2,2]}],
         "scenes":[{"nodes":[0]}],"scene":0)";
  const std::string dir = temp_dir("gltf-trs");
  const TexturedMesh m = load_gltf(b.write(dir + "/trs.gltf", rest));
  ASSERT_EQ(m.num_faces(), 1);
  // p -> 10 * (T + Rz90 * 2p): (0,0,0) -> (10,20,30); (1,0,0) -> (10,40,30); (0,1,0) ->
  // (-10,20,30).
  const Eigen::Vector3f want[3] = {{10, 20, 30}, {10, 40, 30}, {-10, 20, 30}};
  for (int c = 0; c < 3; ++c) EXPECT_LT((corner_position(m, 0, c) - want[c]).norm(), 1e-4f) << c;
  EXPECT_GT(face_normal(m, 0).z(), 0.0);
}

TEST(GltfLoad, MeshUsedByTwoNodesAppearsTwice) {
  GltfBuilder b;
  const std::string rest =
      one_triangle(b) +
      R"(,"nodes":[{"mesh":0,"translation":[10,0,0]},{"mesh":0,"translation":[0,20,0]}],
                               "scenes":[{"nodes":[0,1]}])";
  const std::string dir = temp_dir("gltf-instances");
  const TexturedMesh m = load_gltf(b.write(dir + "/instances.gltf", rest));
  ASSERT_EQ(m.num_faces(), 2);
  ASSERT_EQ(m.num_vertices(), 6);  // not shared between instances
  ASSERT_EQ(m.num_uvs(), 6);
  const Eigen::Vector3f tri[3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(corner_position(m, 0, c), tri[c] + Eigen::Vector3f(10, 0, 0));
    EXPECT_EQ(corner_position(m, 1, c), tri[c] + Eigen::Vector3f(0, 20, 0));
    EXPECT_EQ(m.corner_uv(0, c), m.corner_uv(1, c));
    EXPECT_NE(m.face_vertex(0, c), m.face_vertex(1, c));
  }
  // No material in the file: both faces get the one default material.
  ASSERT_EQ(m.materials.size(), 1u);
  EXPECT_EQ(m.materials[0].name, "default");
  EXPECT_EQ(m.face_materials, (std::vector<int32_t>{0, 0}));
}

TEST(GltfLoad, FaceOrderIsDepthFirstInChildOrder) {
  GltfBuilder b;
  // Mesh k is one triangle at z = k.
  std::vector<std::string> meshes;
  for (int k = 0; k < 3; ++k) {
    const float z = static_cast<float>(k);
    const int pos = b.floats({0, 0, z, 1, 0, z, 0, 1, z}, "VEC3", 3);
    meshes.push_back(R"({"primitives":[{"attributes":{"POSITION":)" + std::to_string(pos) + "}}]}");
  }
  // Node 0 (mesh 0) has children [2, 1]; node 2 (mesh 2) has child 3 (mesh 0); node 1 has mesh 1.
  // Node 4 (mesh 1) is a root that scene 1 does not use.
  const std::string rest =
      "\"meshes\":[" + join(meshes) + "]" +
      R"(,"nodes":[{"mesh":0,"children":[2,1]},{"mesh":1},{"mesh":2,"children":[3]},{"mesh":0},{"mesh":1}],
                               "scenes":[{"nodes":[4]},{"nodes":[0]}],"scene":1)";
  const std::string dir = temp_dir("gltf-order");
  const TexturedMesh m = load_gltf(b.write(dir + "/order.gltf", rest));
  ASSERT_EQ(m.num_faces(), 4);
  const float want_z[4] = {0, 2, 0, 1};  // node 0, node 2, node 3, node 1
  for (int f = 0; f < 4; ++f) EXPECT_EQ(corner_position(m, f, 0).z(), want_z[f]) << f;
  EXPECT_TRUE(m.face_uvs.empty());  // no primitive has UVs
  EXPECT_FALSE(m.has_uvs());

  // Without "scenes", every root node (0 and 4) is loaded, in node order.
  const std::string no_scene =
      "\"meshes\":[" + join(meshes) + "]" +
      R"(,"nodes":[{"mesh":0,"children":[2,1]},{"mesh":1},{"mesh":2,"children":[3]},{"mesh":0},{"mesh":1}])";
  const TexturedMesh all = load_gltf(b.write(dir + "/roots.gltf", no_scene));
  ASSERT_EQ(all.num_faces(), 5);
  EXPECT_EQ(corner_position(all, 4, 0).z(), 1.f);
}

TEST(GltfLoad, MirroringTransformKeepsFacesCounterClockwise) {
  GltfBuilder b;
  const std::string rest =
      one_triangle(b) + R"(,"nodes":[{"mesh":0,"scale":[-1,1,1]}],"scenes":[{"nodes":[0]}])";
  const std::string dir = temp_dir("gltf-mirror");
  const TexturedMesh m = load_gltf(b.write(dir + "/mirror.gltf", rest));
  ASSERT_EQ(m.num_faces(), 1);
  // The mirrored triangle (0,0,0) (-1,0,0) (0,1,0) is seen from +z as it was: normal +z, so two
  // corners must be swapped; each corner keeps its own UV.
  EXPECT_GT(face_normal(m, 0).z(), 0.0);
  for (int c = 0; c < 3; ++c) {
    const Eigen::Vector3f p = corner_position(m, 0, c);
    const Eigen::Vector2f uv = m.corner_uv(0, c);
    // File UVs: (0,0)@(0,0,0), (1,0)@(1,0,0), (0,1)@(0,1,0); stored v = 1 - v.
    EXPECT_EQ(uv.x(), -p.x());
    EXPECT_EQ(uv.y(), 1.f - p.y());
  }
  // The same file without the mirror keeps the file's corner order.
  const std::string plain = one_triangle(b) + R"(,"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}])";
  const TexturedMesh p = load_gltf(b.write(dir + "/plain.gltf", plain));
  EXPECT_EQ(corner_position(p, 0, 1), Eigen::Vector3f(1, 0, 0));
}

TEST(GltfLoad, StripsFansAndSkippedPointsAndLines) {
  GltfBuilder b;
  const int pos = b.floats({0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0, 0, 2, 0}, "VEC3", 3);
  const std::vector<uint8_t> strip = {0, 1, 2, 3, 4};
  const int sidx = b.accessor(b.view(strip), kU8, 5, "SCALAR");
  const std::string p = std::to_string(pos);
  const std::string rest =
      R"("meshes":[{"primitives":[
           {"attributes":{"POSITION":)" +
      p + R"(},"indices":)" + std::to_string(sidx) + R"(,"mode":5},
           {"attributes":{"POSITION":)" +
      p + R"(},"mode":0},
           {"attributes":{"POSITION":)" +
      p + R"(},"mode":6},
           {"attributes":{"POSITION":)" +
      p + R"(},"mode":1}]}],
         "nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}])";
  const std::string dir = temp_dir("gltf-modes");
  const std::string file = b.write(dir + "/modes.gltf", rest);
  ::testing::internal::CaptureStderr();
  const TexturedMesh m = load_gltf(file);
  const std::string err = ::testing::internal::GetCapturedStderr();
  ASSERT_EQ(m.num_faces(), 6);
  // Strip (vertices 0..4): {0,1,2}, {1,3,2}, {2,3,4}; fan (vertices 5..9): {6,7,5}, {7,8,5},
  // {8,9,5}.
  const std::vector<int32_t> want = {0, 1, 2, 1, 3, 2, 2, 3, 4, 6, 7, 5, 7, 8, 5, 8, 9, 5};
  EXPECT_EQ(m.faces, want);
  EXPECT_EQ(m.num_vertices(), 10);  // the point and line primitives add no vertices
  // One warning for both skipped primitives.
  EXPECT_TRUE(contains(err, "skipped 2 point or line primitive")) << err;
  EXPECT_EQ(err.find("skipped"), err.rfind("skipped")) << err;
}

TEST(GltfLoad, IndexTypesInterleavedStrideAndSparse) {
  GltfBuilder b;
  // Interleaved vertex buffer: position (12 bytes) + uv (8 bytes), byteStride 20.
  const std::vector<float> inter = {0,    0,     0, 0.0f, 0.0f, 2,     0,   0,
                                    0.5f, 0.25f, 0, 3,    0,    0.75f, 1.0f};
  const int iv = b.view(inter, 20);
  const int pos = b.accessor(iv, kFloat, 3, "VEC3");
  const int uv = b.accessor(iv, kFloat, 3, "VEC2", ",\"byteOffset\":12");
  const std::vector<uint8_t> i8 = {0, 1, 2};
  const std::vector<uint16_t> i16 = {0, 1, 2};
  const std::vector<uint32_t> i32 = {0, 1, 2};
  const int a8 = b.accessor(b.view(i8), kU8, 3, "SCALAR");
  const int a16 = b.accessor(b.view(i16), kU16, 3, "SCALAR");
  const int a32 = b.accessor(b.view(i32), kU32, 3, "SCALAR");
  // Sparse: the tightly packed positions with vertex 1 replaced by (5, 5, 5).
  const std::vector<uint16_t> sparse_index = {1};
  const std::vector<float> sparse_value = {5, 5, 5};
  const int siv = b.view(sparse_index);
  const int svv = b.view(sparse_value);
  const int base = b.view(std::vector<float>{0, 0, 0, 2, 0, 0, 0, 3, 0});
  const std::string sparse =
      ",\"sparse\":{\"count\":1,\"indices\":{\"bufferView\":" + std::to_string(siv) +
      ",\"componentType\":5123},\"values\":{\"bufferView\":" + std::to_string(svv) + "}}";
  const int spos = b.accessor(base, kFloat, 3, "VEC3", sparse);
  const int zpos = b.accessor(-1, kFloat, 3, "VEC3", sparse);  // no buffer view: zeros + sparse
  auto prim = [&](int position, int indices) {
    return R"({"attributes":{"POSITION":)" + std::to_string(position) + R"(,"TEXCOORD_0":)" +
           std::to_string(uv) + R"(},"indices":)" + std::to_string(indices) + "}";
  };
  const std::string rest = R"("meshes":[{"primitives":[)" + prim(pos, a8) + "," + prim(pos, a16) +
                           "," + prim(pos, a32) + "," + prim(spos, a16) + "," + prim(zpos, a8) +
                           R"(]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}])";
  const std::string dir = temp_dir("gltf-accessors");
  const TexturedMesh m = load_gltf(b.write(dir + "/accessors.gltf", rest));
  ASSERT_EQ(m.num_faces(), 5);
  for (int f = 0; f < 3; ++f) {
    EXPECT_EQ(corner_position(m, f, 0), Eigen::Vector3f(0, 0, 0));
    EXPECT_EQ(corner_position(m, f, 1), Eigen::Vector3f(2, 0, 0));
    EXPECT_EQ(corner_position(m, f, 2), Eigen::Vector3f(0, 3, 0));
    EXPECT_EQ(m.corner_uv(f, 1), Eigen::Vector2f(0.5f, 0.75f));
    EXPECT_EQ(m.corner_uv(f, 2), Eigen::Vector2f(0.75f, 0.0f));
  }
  EXPECT_EQ(corner_position(m, 3, 1), Eigen::Vector3f(5, 5, 5));
  EXPECT_EQ(corner_position(m, 3, 2), Eigen::Vector3f(0, 3, 0));
  EXPECT_EQ(corner_position(m, 4, 0), Eigen::Vector3f(0, 0, 0));
  EXPECT_EQ(corner_position(m, 4, 1), Eigen::Vector3f(5, 5, 5));
  EXPECT_EQ(corner_position(m, 4, 2), Eigen::Vector3f(0, 0, 0));
}

TEST(GltfLoad, VertexColorsFromNormalisedIntegers) {
  GltfBuilder b;
  const std::string tri = triangle_mesh(b);  // mesh 0, no colours
  const int pos = b.floats({0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3", 3);
  const std::vector<uint8_t> rgba = {255, 0, 51, 7, 0, 255, 102, 7, 128, 128, 128, 7};
  const int col8 = b.accessor(b.view(rgba), kU8, 3, "VEC4", ",\"normalized\":true");
  const std::vector<uint16_t> rgb = {65535, 0, 13107, 0, 65535, 0, 0, 0, 65535};
  const int col16 = b.accessor(b.view(rgb), kU16, 3, "VEC3", ",\"normalized\":true");
  const std::string p = std::to_string(pos);
  const std::string rest = "\"meshes\":[" + tri + R"(,{"primitives":[
      {"attributes":{"POSITION":)" +
                           p + R"(,"COLOR_0":)" + std::to_string(col8) + R"(}},
      {"attributes":{"POSITION":)" +
                           p + R"(,"COLOR_0":)" + std::to_string(col16) + R"(}}]}],
      "nodes":[{"mesh":0},{"mesh":1}],"scenes":[{"nodes":[0,1]}])";
  const std::string dir = temp_dir("gltf-colors");
  const TexturedMesh m = load_gltf(b.write(dir + "/colors.gltf", rest));
  ASSERT_EQ(m.num_vertices(), 9);
  ASSERT_EQ(m.colors.size(), 27u);
  const std::vector<float> want = {
      1, 1, 1,    1, 1, 1,    1,           1,           1,  // mesh 0 has none: white
      1, 0, 0.2f, 0, 1, 0.4f, 128 / 255.f, 128 / 255.f, 128 / 255.f, 1, 0, 0.2f, 0, 1, 0, 0, 0, 1};
  for (size_t i = 0; i < want.size(); ++i) EXPECT_NEAR(m.colors[i], want[i], 1e-6f) << i;
  // Faces of mesh 0 have UVs, faces of mesh 1 have none.
  EXPECT_NE(m.face_uvs[0], kNone);
  EXPECT_EQ(m.face_uvs[3], kNone);
}

/// A 2 x 2 RGB image: top-left red, top-right green, bottom-left blue, bottom-right white.
Image quadrant_image() {
  return test::make_image(2, 2, [](int x, int y) -> unsigned {
    const unsigned colours[2][2] = {{0xFF0000u, 0x00FF00u}, {0x0000FFu, 0xFFFFFFu}};
    return colours[y][x];
  });
}

TEST(GltfMaterials, UvFlipTexCoordSetWrapModesAndTransform) {
  GltfBuilder b;
  const int pos = b.floats({0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3", 3);
  // TEXCOORD_0 is a decoy; TEXCOORD_1 (used by material 0) puts the corners in the top-left,
  // top-right and bottom-left quadrants of the image (glTF: v down from the top row).
  const int uv0 = b.floats({0.9f, 0.9f, 0.9f, 0.9f, 0.9f, 0.9f}, "VEC2", 2);
  const int uv1 = b.floats({0.25f, 0.25f, 0.75f, 0.25f, 0.25f, 0.75f}, "VEC2", 2);
  const std::vector<uint8_t> png = encode_png(quadrant_image());
  auto with = [&](int material) {
    return R"({"attributes":{"POSITION":)" + std::to_string(pos) + R"(,"TEXCOORD_0":)" +
           std::to_string(uv0) + R"(,"TEXCOORD_1":)" + std::to_string(uv1) + R"(},"material":)" +
           std::to_string(material) + "}";
  };
  const std::string rest = R"("meshes":[{"primitives":[)" + with(0) + "," + with(1) + R"(]}],
         "nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}],
         "images":[{"uri":"data:image/png;base64,)" +
                           base64(png) + R"("}],
         "samplers":[{"wrapS":33071,"wrapT":33648}],
         "textures":[{"source":0,"sampler":0},{"source":0}],
         "materials":[
           {"name":"set1","pbrMetallicRoughness":{"baseColorFactor":[0.5,0.25,1,0.75],
              "baseColorTexture":{"index":0,"texCoord":1}}},
           {"name":"xf","pbrMetallicRoughness":{"baseColorTexture":{"index":1,"texCoord":1,
              "extensions":{"KHR_texture_transform":{"offset":[0.5,0.25],"rotation":0.3,"scale":[2,0.5],"texCoord":0}}}}}])";
  const std::string dir = temp_dir("gltf-materials");
  const TexturedMesh m = load_gltf(b.write(dir + "/materials.gltf", rest));
  ASSERT_EQ(m.num_faces(), 2);
  ASSERT_EQ(m.materials.size(), 2u);
  ASSERT_EQ(m.images.size(), 1u);  // one glTF image used by two textures
  const Material& set1 = m.materials[0];
  EXPECT_EQ(set1.name, "set1");
  EXPECT_EQ(set1.base_color, (std::array<float, 4>{0.5f, 0.25f, 1.f, 0.75f}));
  EXPECT_EQ(set1.wrap_u, WrapMode::kClampToEdge);
  EXPECT_EQ(set1.wrap_v, WrapMode::kMirroredRepeat);
  EXPECT_EQ(set1.base_color_image, 0);
  EXPECT_TRUE(set1.uv_transform.is_identity());
  EXPECT_EQ(m.images[0].width, 2);
  EXPECT_EQ(m.images[0].height, 2);
  EXPECT_EQ(m.images[0].encoded, png);

  // Face 0 uses TEXCOORD_1, flipped to v up; each corner's texel is the glTF one.
  EXPECT_EQ(m.corner_uv(0, 0), Eigen::Vector2f(0.25f, 0.75f));
  EXPECT_EQ(m.corner_uv(0, 1), Eigen::Vector2f(0.75f, 0.75f));
  EXPECT_EQ(m.corner_uv(0, 2), Eigen::Vector2f(0.25f, 0.25f));
  const Image& img = m.images[0];
  const uint8_t red[3] = {255, 0, 0}, green[3] = {0, 255, 0}, blue[3] = {0, 0, 255};
  EXPECT_EQ(std::memcmp(texel_v_up(img, 0.25f, 0.75f), red, 3), 0);
  EXPECT_EQ(std::memcmp(texel_v_up(img, 0.75f, 0.75f), green, 3), 0);
  EXPECT_EQ(std::memcmp(texel_v_up(img, 0.25f, 0.25f), blue, 3), 0);

  // Face 1: the extension's texCoord 0 overrides the textureInfo's 1; the transform is converted
  // so that texsal's v-up application matches glTF's v-down one.
  const Material& xf = m.materials[1];
  EXPECT_EQ(xf.wrap_u, WrapMode::kRepeat);  // texture 1 has no sampler
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(m.corner_uv(1, c).y(), 1.f - 0.9f, 1e-6f);
  const Eigen::Vector2d probes[3] = {{0.1, 0.2}, {0.9, 0.4}, {-0.3, 1.7}};
  for (const Eigen::Vector2d& file_uv : probes) {
    const Eigen::Vector2d want = gltf_transform(0.5, 0.25, 0.3, 2, 0.5, file_uv);
    const Eigen::Vector2d got = texsal_transform(xf.uv_transform, {file_uv.x(), 1.0 - file_uv.y()});
    EXPECT_NEAR(got.x(), want.x(), 1e-6);
    EXPECT_NEAR(1.0 - got.y(), want.y(), 1e-6);
  }
}

// ---- errors
// --------------------------------------------------------------------------------------

TEST(GltfErrors, MissingFile) {
  const std::string path = temp_dir("gltf-missing") + "/nope.glb";
  const std::string e = error_of<IOError>([&] { load_gltf(path); });
  EXPECT_TRUE(contains(e, path)) << e;
  EXPECT_TRUE(contains(e, "no such file")) << e;
}

TEST(GltfErrors, TruncatedGlb) {
  const std::vector<uint8_t> duck =
      read_file_bytes(corpus_mesh("gltf-sample-assets/Duck/Duck.glb"));
  const std::string dir = temp_dir("gltf-truncated");
  for (size_t keep : {size_t{10}, size_t{100}, duck.size() / 2, duck.size() - 1}) {
    SCOPED_TRACE(keep);
    const std::string path = write_bytes(dir + "/cut" + std::to_string(keep) + ".glb",
                                         std::vector<uint8_t>(duck.begin(), duck.begin() + keep));
    const std::string e = error_of<InvalidInputError>([&] { load_gltf(path); });
    EXPECT_TRUE(contains(e, path)) << e;
    EXPECT_TRUE(contains(e, "truncated")) << e;
  }
  // The header's length is right but the BIN chunk claims more bytes than there are.
  std::vector<uint8_t> bad = duck;
  uint32_t json_length;
  std::memcpy(&json_length, bad.data() + 12, 4);
  const uint32_t huge = static_cast<uint32_t>(duck.size());
  std::memcpy(bad.data() + 20 + json_length, &huge, 4);
  const std::string e =
      error_of<InvalidInputError>([&] { load_gltf(write_bytes(dir + "/bin.glb", bad)); });
  EXPECT_TRUE(contains(e, "BIN chunk")) << e;
}

TEST(GltfErrors, GarbageBytes) {
  const std::string dir = temp_dir("gltf-garbage");
  std::vector<uint8_t> noise(4096);
  uint32_t x = 12345;
  for (uint8_t& byte : noise) {
    x = x * 1664525u + 1013904223u;
    byte = static_cast<uint8_t>(x >> 24);
  }
  const std::string glb = write_bytes(dir + "/noise.glb", noise);
  std::string e = error_of<InvalidInputError>([&] { load_gltf(glb); });
  EXPECT_TRUE(contains(e, glb)) << e;
  EXPECT_TRUE(contains(e, "not a binary glTF")) << e;

  // Broken JSON: tinygltf's parser message is surfaced.
  const std::string gltf =
      write_text(dir + "/noise.gltf", "{\"asset\": {\"version\": \"2.0\"}, \"nodes\": [ }");
  e = error_of<InvalidInputError>([&] { load_gltf(gltf); });
  EXPECT_TRUE(contains(e, gltf)) << e;
  EXPECT_TRUE(contains(e, "not a valid glTF")) << e;
  EXPECT_TRUE(contains(e, "tinygltf: ")) << e;
  EXPECT_TRUE(contains(e, "parse")) << e;
  const std::string binary_gltf = write_bytes(dir + "/noise2.gltf", noise);
  EXPECT_THROW(load_gltf(binary_gltf), InvalidInputError);

  // "glTF" magic, then noise.
  std::vector<uint8_t> magic = noise;
  std::memcpy(magic.data(), "glTF\x02\0\0\0", 8);
  e = error_of<InvalidInputError>([&] { load_gltf(write_bytes(dir + "/magic.glb", magic)); });
  EXPECT_TRUE(contains(e, "magic.glb")) << e;

  // Valid JSON that is not glTF.
  e = error_of<InvalidInputError>(
      [&] { load_gltf(write_text(dir + "/empty.gltf", "{\"nodes\": []}")); });
  EXPECT_TRUE(contains(e, "asset")) << e;
}

/// Copies Duck.gltf and the listed companions into a fresh folder.
std::string duck_copy(const std::string& tag, const std::vector<std::string>& companions) {
  const std::string dir = temp_dir(tag);
  const std::string src = corpus_mesh("gltf-sample-assets/Duck/glTF/");
  fs::copy_file(src + "Duck.gltf", dir + "/Duck.gltf");
  for (const std::string& name : companions) fs::copy_file(src + name, dir + "/" + name);
  return dir + "/Duck.gltf";
}

TEST(GltfErrors, MissingExternalBuffer) {
  const std::string path = duck_copy("gltf-nobin", {"DuckCM.png"});
  const std::string e = error_of<IOError>([&] { load_gltf(path); });
  EXPECT_TRUE(contains(e, path)) << e;
  EXPECT_TRUE(contains(e, "Duck0.bin")) << e;
}

TEST(GltfErrors, MissingImageThrowsOrWarnsAndDropsTheTexture) {
  const std::string path = duck_copy("gltf-noimage", {"Duck0.bin"});
  const std::string e = error_of<IOError>([&] { load_gltf(path); });
  EXPECT_TRUE(contains(e, path)) << e;
  EXPECT_TRUE(contains(e, "DuckCM.png")) << e;
  EXPECT_TRUE(contains(e, "material 0 'blinn3-fx'")) << e;

  LoadOptions lenient;
  lenient.require_images = false;
  ::testing::internal::CaptureStderr();
  const TexturedMesh m = load_gltf(path, lenient);
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(m.num_faces(), 4212);
  ASSERT_EQ(m.materials.size(), 1u);
  EXPECT_EQ(m.materials[0].base_color_image, kNone);
  EXPECT_TRUE(m.images.empty());
  EXPECT_TRUE(contains(err, "DuckCM.png")) << err;
  EXPECT_TRUE(contains(err, "dropped")) << err;

  // load_images = false never touches the image.
  LoadOptions geometry;
  geometry.load_images = false;
  EXPECT_EQ(load_gltf(path, geometry).materials[0].base_color_image, kNone);
}

TEST(GltfErrors, UndecodableEmbeddedImage) {
  GltfBuilder b;
  const std::string rest = one_triangle(b, ",\"material\":0") +
                           R"(,"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}],
      "images":[{"uri":"data:image/png;base64,)" +
                           base64({1, 2, 3, 4, 5, 6, 7, 8}) + R"("}],
      "textures":[{"source":0}],"materials":[{"pbrMetallicRoughness":{"baseColorTexture":{"index":0}}}])";
  const std::string path = b.write(temp_dir("gltf-badimage") + "/badimage.gltf", rest);
  const std::string e = error_of<InvalidInputError>([&] { load_gltf(path); });
  EXPECT_TRUE(contains(e, path)) << e;
  EXPECT_TRUE(contains(e, "image 0")) << e;
  LoadOptions lenient;
  lenient.require_images = false;
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(load_gltf(path, lenient).materials[0].base_color_image, kNone);
  EXPECT_TRUE(contains(::testing::internal::GetCapturedStderr(), "cannot decode"));
}

TEST(GltfErrors, IndexOutOfRange) {
  GltfBuilder b;
  const int pos = b.floats({0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3", 3);
  const int idx = b.accessor(b.view(std::vector<uint16_t>{0, 1, 7}), kU16, 3, "SCALAR");
  const std::string rest = R"("meshes":[{"primitives":[{"attributes":{"POSITION":)" +
                           std::to_string(pos) + R"(},"indices":)" + std::to_string(idx) +
                           R"(}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}])";
  const std::string path = b.write(temp_dir("gltf-index") + "/index.gltf", rest);
  const std::string e = error_of<InvalidInputError>([&] { load_gltf(path); });
  EXPECT_TRUE(contains(e, path)) << e;
  EXPECT_TRUE(contains(e, "mesh 0 primitive 0 indices (accessor 1)")) << e;
  EXPECT_TRUE(contains(e, "index 7 at position 2")) << e;
}

TEST(GltfErrors, NonFinitePosition) {
  GltfBuilder b;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const int pos = b.floats({0, 0, 0, 1, nan, 0, 0, 1, 0}, "VEC3", 3);
  const std::string rest = R"("meshes":[{"primitives":[{"attributes":{"POSITION":)" +
                           std::to_string(pos) +
                           R"(}}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}])";
  const std::string path = b.write(temp_dir("gltf-nan") + "/nan.gltf", rest);
  const std::string e = error_of<InvalidInputError>([&] { load_gltf(path); });
  EXPECT_TRUE(contains(e, "mesh 0 primitive 0 POSITION (accessor 0)")) << e;
  EXPECT_TRUE(contains(e, "vertex 1")) << e;
  EXPECT_TRUE(contains(e, "non-finite")) << e;
}

TEST(GltfErrors, AccessorOrBufferViewOutOfBounds) {
  const std::string dir = temp_dir("gltf-bounds");
  {
    // The accessor claims 4 vertices, the buffer view holds 3.
    GltfBuilder b;
    const int pos =
        b.accessor(b.view(std::vector<float>{0, 0, 0, 1, 0, 0, 0, 1, 0}), kFloat, 4, "VEC3");
    const std::string rest = R"("meshes":[{"primitives":[{"attributes":{"POSITION":)" +
                             std::to_string(pos) +
                             R"(}}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}])";
    const std::string e =
        error_of<InvalidInputError>([&] { load_gltf(b.write(dir + "/acc.gltf", rest)); });
    EXPECT_TRUE(contains(e, "acc.gltf: mesh 0 primitive 0 POSITION (accessor 0)")) << e;
    EXPECT_TRUE(contains(e, "past the end of buffer view 0")) << e;
  }
  {
    // The buffer view runs past the buffer.
    GltfBuilder b;
    const int pos =
        b.accessor(b.view(std::vector<float>{0, 0, 0, 1, 0, 0, 0, 1, 0}), kFloat, 3, "VEC3");
    b.views[0] = R"({"buffer":0,"byteOffset":16,"byteLength":36})";
    const std::string rest = R"("meshes":[{"primitives":[{"attributes":{"POSITION":)" +
                             std::to_string(pos) +
                             R"(}}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}])";
    const std::string e =
        error_of<InvalidInputError>([&] { load_gltf(b.write(dir + "/view.gltf", rest)); });
    EXPECT_TRUE(contains(e, "buffer view 0 covers bytes 16..52 but buffer 0 has 36 bytes")) << e;
  }
  {
    // A GLB whose embedded image's buffer view lies outside the BIN chunk.
    GltfBuilder b;
    const std::string tri = one_triangle(b, ",\"material\":0");
    b.views.push_back(R"({"buffer":0,"byteOffset":100000,"byteLength":64})");
    const std::string rest = tri + R"(,"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}],
        "images":[{"bufferView":2,"mimeType":"image/png"}],"textures":[{"source":0}],
        "materials":[{"pbrMetallicRoughness":{"baseColorTexture":{"index":0}}}])";
    const std::string path = write_bytes(dir + "/image.glb", make_glb(b.json(rest, true), b.bin));
    const std::string e = error_of<InvalidInputError>([&] { load_gltf(path); });
    EXPECT_TRUE(contains(e, "image 0")) << e;
    EXPECT_TRUE(contains(e, "buffer view 2 covers bytes 100000..100064")) << e;
  }
  {
    // A primitive that refers to an accessor that does not exist.
    GltfBuilder b;
    b.floats({0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3", 3);
    const std::string rest =
        R"("meshes":[{"primitives":[{"attributes":{"POSITION":0,"TEXCOORD_0":9}}]}],
                                "nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}])";
    const std::string e =
        error_of<InvalidInputError>([&] { load_gltf(b.write(dir + "/missing.gltf", rest)); });
    EXPECT_TRUE(contains(e, "TEXCOORD_0: refers to accessor 9 but the file has 1 accessors")) << e;
  }
}

TEST(GltfErrors, CyclesAndCompressionAreRejected) {
  const std::string dir = temp_dir("gltf-cycle");
  GltfBuilder b;
  const std::string tri = one_triangle(b);
  std::string e = error_of<InvalidInputError>([&] {
    load_gltf(b.write(
        dir + "/cycle.gltf",
        tri + R"(,"nodes":[{"mesh":0,"children":[1]},{"children":[0]}],"scenes":[{"nodes":[0]}])"));
  });
  EXPECT_TRUE(contains(e, "node 0")) << e;
  EXPECT_TRUE(contains(e, "ancestor")) << e;
  e = error_of<InvalidInputError>([&] {
    load_gltf(
        b.write(dir + "/draco.gltf", tri + R"(,"extensionsRequired":["KHR_draco_mesh_compression"],
                                                     "nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}])"));
  });
  EXPECT_TRUE(contains(e, "KHR_draco_mesh_compression")) << e;
}

// ---- save_glb
// ------------------------------------------------------------------------------------

TEST(GltfSave, DuckRoundTrip) {
  const TexturedMesh duck = load_gltf(corpus_mesh("gltf-sample-assets/Duck/Duck.glb"));
  const std::string path = temp_dir("gltf-save-duck") + "/duck.glb";
  save_glb(duck, path);
  const TexturedMesh back = load_gltf(path);
  expect_same_faces(duck, back, 1e-6f);
  EXPECT_EQ(back.num_vertices(), duck.num_vertices());  // one primitive: the same 2399 vertices
  ASSERT_EQ(back.materials.size(), 1u);
  expect_same_material(duck.materials[0], back.materials[0], 0.f);
  ASSERT_EQ(back.images.size(), 1u);
  expect_same_image(duck.images[0], back.images[0]);
  EXPECT_EQ(back.images[0].encoded, duck.images[0].encoded);  // not re-encoded
  EXPECT_EQ(back.images[0].mime_type, "image/png");
  EXPECT_EQ(test::list_dir(fs::path(path).parent_path().string()),
            std::vector<std::string>{"duck.glb"});
}

TEST(GltfSave, SheenChairRoundTripKeepsTransformsAndSharedImages) {
  const TexturedMesh chair =
      load_gltf(corpus_mesh("gltf-sample-assets/SheenChair/glTF/SheenChair.gltf"));
  const std::string path = temp_dir("gltf-save-chair") + "/chair.glb";
  save_glb(chair, path);
  const TexturedMesh back = load_gltf(path);
  expect_same_faces(chair, back, 1e-6f);
  EXPECT_EQ(back.face_materials, chair.face_materials);
  ASSERT_EQ(back.materials.size(), chair.materials.size());
  for (size_t i = 0; i < chair.materials.size(); ++i) {
    expect_same_material(chair.materials[i], back.materials[i], 1e-6f);
    EXPECT_EQ(back.materials[i].base_color_image, chair.materials[i].base_color_image);
  }
  ASSERT_EQ(back.images.size(), chair.images.size());
  for (size_t i = 0; i < chair.images.size(); ++i) {
    EXPECT_EQ(back.images[i].encoded, chair.images[i].encoded);
    EXPECT_EQ(back.images[i].name, chair.images[i].name);
  }
}

TEST(GltfSave, SeamCornersAreSplitAndSharedCornersMerged) {
  const std::string dir = temp_dir("gltf-save-seam");
  // seam_strip: 6 positions, 6 UVs, every corner its own (position, uv) pair.
  const TexturedMesh seam = test::seam_strip();
  save_glb(seam, dir + "/seam.glb");
  const TexturedMesh back = load_gltf(dir + "/seam.glb");
  expect_same_faces(seam, back, 1e-6f);
  EXPECT_EQ(back.num_vertices(), 6);
  // kNone material faces come back with the default material.
  ASSERT_EQ(back.materials.size(), 1u);
  EXPECT_EQ(back.materials[0].name, "default");

  // A quad whose diagonal is shared in position but not in UV: 4 positions -> 6 glTF vertices.
  TexturedMesh quad;
  quad.positions = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
  quad.faces = {0, 1, 2, 0, 2, 3};
  quad.uvs = {0, 0, 0.5f, 0, 0.5f, 0.5f, 0.6f, 0, 1, 0.5f, 0.6f, 0.5f};
  quad.face_uvs = {0, 1, 2, 3, 4, 5};
  save_glb(quad, dir + "/quad.glb");
  const TexturedMesh qback = load_gltf(dir + "/quad.glb");
  expect_same_faces(quad, qback, 1e-6f);
  EXPECT_EQ(qback.num_vertices(), 6);

  // Corners sharing position and UV are one glTF vertex: cube() has 24 distinct pairs,
  // open_strip(3) 8 (its UV index equals its position index).
  save_glb(test::cube(), dir + "/cube.glb");
  const TexturedMesh cube = load_gltf(dir + "/cube.glb");
  expect_same_faces(test::cube(), cube, 1e-6f);
  EXPECT_EQ(cube.num_vertices(), 24);
  save_glb(test::open_strip(3), dir + "/strip.glb");
  EXPECT_EQ(load_gltf(dir + "/strip.glb").num_vertices(), 8);
}

TEST(GltfSave, InterleavedMaterialsKeepTheFaceOrder) {
  TexturedMesh cube = test::cube();
  Material red;
  red.name = "red";
  red.base_color = {1, 0, 0, 1};
  cube.materials.push_back(red);
  for (int f = 0; f < cube.num_faces(); ++f) cube.face_materials[f] = (f % 3 == 1) ? 1 : 0;
  const std::string path = temp_dir("gltf-save-runs") + "/runs.glb";
  save_glb(cube, path);
  const TexturedMesh back = load_gltf(path);
  expect_same_faces(cube, back, 1e-6f);
  EXPECT_EQ(back.face_materials, cube.face_materials);
  ASSERT_EQ(back.materials.size(), 2u);
  expect_same_material(cube.materials[1], back.materials[1], 0.f);
  // Runs [0] [1] [2,3] [4] [5,6] [7] [8,9] [10] [11]; a run's faces share vertices only within the
  // run: [2,3] and [8,9] are both halves of one quad (4 vertices), [5,6] halves of two (6).
  EXPECT_EQ(back.num_vertices(), 3 + 3 + 4 + 3 + 6 + 3 + 4 + 3 + 3);
}

TEST(GltfSave, GeneratedImageTransformWrapAndColorsRoundTrip) {
  TexturedMesh m = test::open_strip(2);
  m.images.push_back(quadrant_image());  // no encoded bytes: written as PNG
  Material mat;
  mat.name = "tiled";
  mat.base_color = {0.5f, 0.6f, 0.7f, 0.8f};
  mat.base_color_image = 0;
  mat.wrap_u = WrapMode::kClampToEdge;
  mat.wrap_v = WrapMode::kMirroredRepeat;
  mat.uv_transform.offset = {0.1f, -0.2f};
  mat.uv_transform.scale = {2.f, 3.f};
  mat.uv_transform.rotation = 0.5f;
  m.materials.push_back(mat);
  m.face_materials.assign(m.num_faces(), 0);
  for (int v = 0; v < m.num_vertices(); ++v) {
    m.colors.insert(m.colors.end(), {v / 10.f, 1.f - v / 10.f, 0.25f});
  }
  const std::string path = temp_dir("gltf-save-image") + "/tiled.glb";
  save_glb(m, path);
  const TexturedMesh back = load_gltf(path);
  expect_same_faces(m, back, 1e-6f);
  ASSERT_EQ(back.materials.size(), 1u);
  expect_same_material(m.materials[0], back.materials[0], 1e-6f);
  ASSERT_EQ(back.images.size(), 1u);
  expect_same_image(m.images[0], back.images[0]);
  EXPECT_EQ(back.images[0].mime_type, "image/png");
  ASSERT_EQ(back.colors.size(), m.colors.size());
  for (int f = 0; f < m.num_faces(); ++f) {
    for (int c = 0; c < 3; ++c) {
      for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(back.colors[3 * back.face_vertex(f, c) + k],
                  m.colors[3 * m.face_vertex(f, c) + k]);
      }
    }
  }
}

TEST(GltfSave, WritesAtomicallyAndValidatesFirst) {
  const std::string dir = temp_dir("gltf-save-atomic");
  const std::string path = dir + "/keep.glb";
  save_glb(test::tetrahedron(), path);
  const std::vector<uint8_t> good = read_file_bytes(path);
  TexturedMesh broken = test::tetrahedron();
  broken.faces[5] = 99;  // out of range
  EXPECT_THROW(save_glb(broken, path), InvalidInputError);
  EXPECT_EQ(read_file_bytes(path), good);  // the good file is untouched
  EXPECT_EQ(test::list_dir(dir), std::vector<std::string>{"keep.glb"});  // no temporary left
  EXPECT_THROW(save_glb(test::tetrahedron(), dir + "/no/such/folder/x.glb"), IOError);
  const TexturedMesh back = load_gltf(path);
  EXPECT_EQ(back.num_faces(), 4);
  EXPECT_TRUE(back.face_uvs.empty());
  for (int f = 0; f < 4; ++f) {
    // Outward normals survive: the tetrahedron is centred at the origin.
    const Eigen::Vector3d centre =
        (corner_position(back, f, 0) + corner_position(back, f, 1) + corner_position(back, f, 2))
            .cast<double>() /
        3.0;
    EXPECT_GT(face_normal(back, f).dot(centre), 0.0) << f;
  }
}

}  // namespace
}  // namespace texsal
