// texsal/render/viewer: the page holds the mesh, its textures and maps as the page script reads
// them (decoded back here from the HTML), nothing it needs comes from outside the file, text
// cannot break out of its elements, and bad input says what is wrong. The page in a real browser
// is web/test/viewer.test.mjs.
#include <gtest/gtest.h>

#include <cstring>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "support/test_helpers.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/render/viewer.h"

namespace texsal::render {
namespace {

const TexturedMesh& spot() {
  static const TexturedMesh m = load_mesh(test::corpus_mesh("keenan-crane/spot/spot_textured.obj"));
  return m;
}

std::string element(const std::string& html, const std::string& id) {
  const size_t open = html.find("id=\"" + id + "\">");
  EXPECT_NE(open, std::string::npos) << id;
  const size_t begin = html.find('>', open) + 1;
  return html.substr(begin, html.find("</script>", begin) - begin);
}

std::vector<uint8_t> unbase64(const std::string& s) {
  std::vector<uint8_t> out;
  uint32_t acc = 0;
  int bits = 0;
  for (const char c : s) {
    int v;
    if (c >= 'A' && c <= 'Z')
      v = c - 'A';
    else if (c >= 'a' && c <= 'z')
      v = c - 'a' + 26;
    else if (c >= '0' && c <= '9')
      v = c - '0' + 52;
    else if (c == '+')
      v = 62;
    else if (c == '/')
      v = 63;
    else
      continue;  // '=' padding
    acc = (acc << 6) | static_cast<uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<uint8_t>(acc >> bits));
    }
  }
  return out;
}

template <typename T>
std::vector<T> section(const std::vector<uint8_t>& blob, const nlohmann::json& s) {
  const size_t offset = s[0], count = s[1];
  EXPECT_EQ(offset % 4, 0u);
  EXPECT_LE(offset + count * sizeof(T), blob.size());
  std::vector<T> v(count);
  std::memcpy(v.data(), blob.data() + offset, count * sizeof(T));
  return v;
}

TEST(Viewer, ThePageHoldsTheMeshAndMapsAsThePageReadsThem) {
  ASSERT_TRUE(viewer_available()) << "built without web/node_modules (run scripts/setup)";
  const TexturedMesh& mesh = spot();
  const int32_t nf = mesh.num_faces();
  std::vector<ViewerMap> maps(2);
  maps[0].label = "index";
  maps[1].label = "parity";
  for (int32_t f = 0; f < nf; ++f) {
    maps[0].values.push_back(static_cast<float>(f));
    maps[1].values.push_back(static_cast<float>(f % 2));
  }
  ViewerOptions options;
  options.title = "spot";
  options.fixations.push_back({17, {1.f, 0.f, 0.f}, 0.25f});
  const std::string html = viewer_html(mesh, maps, options);

  // Every placeholder filled; nothing fetched from elsewhere.
  for (const char* key : {"@TITLE@", "@META@", "@BLOB@", "@SCRIPT@", "@SUMMARY@"})
    EXPECT_EQ(html.find(key), std::string::npos) << key;
  EXPECT_EQ(html.find("<script src"), std::string::npos);
  EXPECT_NE(html.find("three.js"), std::string::npos);  // the bundled licence header is kept
  EXPECT_LT(html.size(), 3'000'000u);

  const nlohmann::json page = nlohmann::json::parse(element(html, "texsal-meta"));
  const std::vector<uint8_t> blob = unbase64(element(html, "texsal-blob"));
  ASSERT_EQ(page["models"].size(), 1u);
  const nlohmann::json& meta = page["models"][0];
  EXPECT_EQ(meta["faces"], nf);
  const std::vector<int32_t> order = section<int32_t>(blob, meta["face"]);
  ASSERT_EQ(order.size(), static_cast<size_t>(nf));
  EXPECT_EQ(std::set<int32_t>(order.begin(), order.end()).size(), static_cast<size_t>(nf));
  const std::vector<float> pos = section<float>(blob, meta["position"]);
  const std::vector<float> uv = section<float>(blob, meta["uv"]);
  ASSERT_EQ(pos.size(), 9u * nf);
  for (int32_t t = 0; t < nf; t += 97)
    for (int c = 0; c < 3; ++c) {
      const Eigen::Vector3f p = mesh.position(mesh.face_vertex(order[t], c));
      EXPECT_EQ(pos[9 * t + 3 * c], p.x());
      EXPECT_EQ(pos[9 * t + 3 * c + 2], p.z());
      EXPECT_EQ(uv[6 * t + 2 * c + 1], mesh.corner_uv(order[t], c).y());
    }
  int32_t grouped = 0;
  for (const nlohmann::json& g : meta["groups"]) grouped += g["count"].get<int32_t>();
  EXPECT_EQ(grouped, nf);

  ASSERT_EQ(meta["maps"].size(), 2u);
  EXPECT_EQ(meta["maps"][0]["label"], "index");
  EXPECT_EQ(meta["maps"][0]["lo"], 0.f);
  EXPECT_EQ(meta["maps"][0]["hi"], static_cast<float>(nf - 1));
  EXPECT_EQ(section<float>(blob, meta["maps"][1]["values"]), maps[1].values);

  // The texture travels as the file's own PNG bytes.
  ASSERT_EQ(page["images"].size(), 1u);
  EXPECT_EQ(page["images"][0]["mime"], "image/png");
  EXPECT_EQ(section<uint8_t>(blob, page["images"][0]["bytes"]), mesh.images[0].encoded);

  // The fixation sits on corner 0 of face 17.
  ASSERT_EQ(meta["fixations"].size(), 1u);
  EXPECT_FLOAT_EQ(meta["fixations"][0][0].get<float>(), mesh.position(mesh.face_vertex(17, 0)).x());
  EXPECT_FLOAT_EQ(meta["fixations"][0][3].get<float>(), 0.25f);
  EXPECT_EQ(page["colormaps"]["turbo"].size(), 768u);
}

TEST(Viewer, SeveralMeshesShareTheirImagesAndKeepTheirOwnMaps) {
  const TexturedMesh& mesh = spot();
  TexturedMesh copy = mesh;  // as simplify's output: the same images, other faces
  copy.faces.resize(3 * 100);
  copy.face_uvs.resize(3 * 100);
  copy.face_materials.resize(100);
  std::vector<ViewerModel> models(2);
  models[0] = {"input", &mesh, {{"saliency", std::vector<float>(mesh.num_faces(), 0.5f)}}, {}};
  models[1] = {"output", &copy, {{"saliency", std::vector<float>(100, 2.f)}}, {}};
  const std::string html = viewer_html(models, {});
  const nlohmann::json page = nlohmann::json::parse(element(html, "texsal-meta"));
  ASSERT_EQ(page["models"].size(), 2u);
  EXPECT_EQ(page["images"].size(), 1u);  // one copy of the texture
  EXPECT_EQ(page["models"][1]["name"], "output");
  EXPECT_EQ(page["models"][1]["faces"], 100);
  EXPECT_EQ(page["models"][1]["maps"][0]["hi"], 2.f);
  EXPECT_EQ(page["models"][1]["materials"][0]["image"], 0);
  models[1].maps[0].values.resize(99);
  EXPECT_THROW(viewer_html(models, {}), InvalidInputError);
}

TEST(Viewer, TextCannotBreakOutOfItsElements) {
  const TexturedMesh& mesh = spot();
  std::vector<ViewerMap> maps(1);
  maps[0].label = "</script><script>alert(1)</script>";
  maps[0].values.assign(mesh.num_faces(), 1.f);
  ViewerOptions options;
  options.title = "<b>spot</b> & \"co\"";
  const std::string html = viewer_html(mesh, maps, options);
  EXPECT_EQ(html.find("<b>spot"), std::string::npos);
  EXPECT_NE(html.find("&lt;b&gt;spot&lt;/b&gt; &amp; &quot;co&quot;"), std::string::npos);
  EXPECT_EQ(html.find("alert(1)</script>"), std::string::npos);
  const nlohmann::json meta = nlohmann::json::parse(element(html, "texsal-meta"));
  EXPECT_EQ(meta["models"][0]["maps"][0]["label"], maps[0].label);  // the label is unchanged
  // A constant map still has a range the page can divide by.
  EXPECT_EQ(meta["models"][0]["maps"][0]["lo"], 1.f);
}

TEST(Viewer, BadInputSaysWhat) {
  const TexturedMesh& mesh = spot();
  std::vector<ViewerMap> maps{{"short map", std::vector<float>(10, 0.f)}};
  try {
    viewer_html(mesh, maps, {});
    FAIL() << "no error for a map of 10 values";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("map 'short map' has 10 values"), std::string::npos)
        << e.what();
  }
  ViewerOptions bad_fixation;
  bad_fixation.fixations.push_back({mesh.num_faces(), {1, 0, 0}, 0.1f});
  EXPECT_THROW(viewer_html(mesh, {}, bad_fixation), InvalidInputError);
  ViewerOptions bad_mode;
  bad_mode.mode = "wireframe";
  EXPECT_THROW(viewer_html(mesh, {}, bad_mode), InvalidInputError);
  EXPECT_THROW(viewer_html(TexturedMesh{}, {}, {}), InvalidInputError);
}

}  // namespace
}  // namespace texsal::render
