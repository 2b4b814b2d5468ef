// End-to-end tests of the texsal binary: real shared meshes, and bad input giving one clear line.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "support/npy_compare.h"
#include "support/test_helpers.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/saliency/face_values.h"

namespace fs = std::filesystem;

namespace texsal {
namespace {

TEST(CliInfo, EverySharedMeshLoadsWithManifestFaceCount) {
  const std::vector<test::ManifestMesh> meshes = test::manifest_meshes();
  ASSERT_GE(meshes.size(), 16u);
  for (const test::ManifestMesh& e : meshes) {
    const test::RunResult r = test::run_texsal("info --json '" + test::corpus_mesh(e.path) + "'");
    ASSERT_EQ(r.exit_code, 0) << e.path << ": " << r.err;
    const nlohmann::json j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["faces"].get<long>(), e.faces) << e.path;
    EXPECT_GT(j["welded_vertices"].get<long>(), 0) << e.path;
    EXPECT_LE(j["welded_vertices"].get<long>(), j["vertices"].get<long>()) << e.path;
  }
}

TEST(CliInfo, SpotIsAClosedManifoldWithOneTexture) {
  const test::RunResult r = test::run_texsal(
      "info --json '" + test::corpus_mesh("keenan-crane/spot/spot_textured.obj") + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["faces"], 5856);
  EXPECT_EQ(j["vertices"], 2930);
  EXPECT_EQ(j["boundary_edges"], 0);
  EXPECT_EQ(j["nonmanifold_edges"], 0);
  EXPECT_EQ(j["edges"], 5856 * 3 / 2);
  EXPECT_EQ(j["components"], 1);
  ASSERT_EQ(j["textures"].size(), 1u);
  EXPECT_EQ(j["textures"][0]["width"], 1024);
  const test::RunResult text =
      test::run_texsal("info '" + test::corpus_mesh("keenan-crane/spot/spot_textured.obj") + "'");
  EXPECT_NE(text.out.find("closed 2-manifold"), std::string::npos) << text.out;
}

TEST(CliPrepare, SpotReproducesReferenceInputs) {
  const std::string dir = test::temp_dir("prepare");
  const test::RunResult r =
      test::run_texsal("prepare '" + test::corpus_mesh("keenan-crane/spot/spot_textured.obj") +
                       "' -o '" + dir + "/in'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::list_dir(dir + "/in").size(), 9u);
  test::expect_matches_reference(dir + "/in", test::reference_inputs(), 1e-5);
}

TEST(CliExport, HeatMapGlbFromValuesAndFeature) {
  const std::string dir = test::temp_dir("export");
  const std::string spot = test::corpus_mesh("keenan-crane/spot/spot_textured.obj");
  std::vector<float> values(5856);
  for (size_t i = 0; i < values.size(); ++i) values[i] = static_cast<float>(i % 100) / 99.f;
  write_face_values(dir + "/v.csv", values);
  test::RunResult r = test::run_texsal("export '" + spot + "' --values '" + dir + "/v.csv' -o '" +
                                       dir + "/heat.glb'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const TexturedMesh heat = load_mesh(dir + "/heat.glb");
  ASSERT_EQ(heat.num_faces(), 5856);
  ASSERT_EQ(heat.colors.size(), 5856u * 9);
  // Face 0 has value 0 (turbo's dark blue end), face 99 value 1 (dark red): red channel grows.
  EXPECT_LT(heat.colors[0], heat.colors[99 * 9]);
  r = test::run_texsal("export '" + spot + "' --feature mean-curvature --csv '" + dir +
                       "/h.csv' -o '" + dir + "/h.ply'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(read_face_values(dir + "/h.csv").size(), 5856u);
  EXPECT_GT(fs::file_size(dir + "/h.ply"), 5856u * 16);
  // With no values: the textured mesh re-saved, loadable, same face count and texture.
  r = test::run_texsal("export '" + spot + "' -o '" + dir + "/copy.glb'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const TexturedMesh copy = load_mesh(dir + "/copy.glb");
  EXPECT_EQ(copy.num_faces(), 5856);
  ASSERT_EQ(copy.images.size(), 1u);
  EXPECT_EQ(copy.images[0].width, 1024);
}

// ---------------------------------------------------------------------------------------------
// Bad input: one line on stderr naming the file, a non-zero exit (not a signal), no output file.

void expect_clean_failure(const std::string& args, const std::string& must_name,
                          const std::string& output, const std::string& needle = "") {
  const test::RunResult r = test::run_texsal(args);
  EXPECT_NE(r.exit_code, 0) << args;
  EXPECT_LT(r.exit_code, 128) << "crashed: " << args << "\n" << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_EQ(r.err.rfind("texsal: error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(must_name), std::string::npos) << r.err;
  if (!needle.empty()) {
    EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
  }
  if (!output.empty()) {
    EXPECT_FALSE(test::file_exists(output)) << "partial output " << output;
    // No temporary files left beside it either.
    for (const std::string& name : test::list_dir(fs::path(output).parent_path().string())) {
      EXPECT_EQ(name.find(".tmp-"), std::string::npos) << name;
    }
  }
}

class CliBadInput : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = test::temp_dir("bad"); }
  std::string file(const std::string& name, const std::string& text) {
    return test::write_text(dir_ + "/" + name, text);
  }
  std::string out(const std::string& name) { return dir_ + "/out/" + name; }
  std::string dir_;
};

TEST_F(CliBadInput, MissingFile) {
  expect_clean_failure("info '" + dir_ + "/nope.obj'", "nope.obj", "", "no such file");
}

TEST_F(CliBadInput, GarbageObj) {
  const std::string p = file("garbage.obj", std::string("\x7f\x45\x4c\x46\x02\x01\x01\0\0\0", 10) +
                                                std::string(2000, '\xff'));
  expect_clean_failure("info '" + p + "'", "garbage.obj", "");
}

TEST_F(CliBadInput, TruncatedObj) {
  const std::string spot =
      test::read_text(test::corpus_mesh("keenan-crane/spot/spot_triangulated.obj"));
  // Cut in the middle of the face list, inside a line: the last face refers to a missing vertex
  // or is incomplete. Keep the vertices so it is the faces that are truncated.
  const size_t f = spot.find("\nf ");
  const std::string p = file("truncated.obj", spot.substr(0, f + 2000) + "\nf 1/1 2");
  expect_clean_failure("prepare '" + p + "' -o '" + out("t") + "'", "truncated.obj", out("t"));
}

TEST_F(CliBadInput, ObjFaceIndexOutOfRange) {
  const std::string p = file("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 9\n");
  expect_clean_failure("info '" + p + "'", "range.obj", "", "9");
}

TEST_F(CliBadInput, ObjNonFiniteCoordinates) {
  const std::string p = file("nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
  expect_clean_failure("info '" + p + "'", "nan.obj", "", "non-finite");
}

TEST_F(CliBadInput, ObjMissingTextureImage) {
  file("m.mtl", "newmtl a\nKd 1 1 1\nmap_Kd missing_texture.png\n");
  const std::string p = file("tex.obj",
                             "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\n"
                             "vt 0 1\nusemtl a\nf 1/1 2/2 3/3\n");
  expect_clean_failure("info '" + p + "'", "missing_texture.png", "");
}

TEST_F(CliBadInput, GarbageAndTruncatedGlb) {
  const std::string g = file("garbage.glb", std::string(500, 'x'));
  expect_clean_failure("info '" + g + "'", "garbage.glb", "");
  const std::string duck = test::read_text(test::corpus_mesh("gltf-sample-assets/Duck/Duck.glb"));
  const std::string t = file("truncated.glb", duck.substr(0, duck.size() / 2));
  expect_clean_failure("export '" + t + "' -o '" + out("x.glb") + "'", "truncated.glb",
                       out("x.glb"));
  const std::string j = file("broken.gltf", "{\"asset\": {\"version\": \"2.0\"}, \"meshes\": [");
  expect_clean_failure("info '" + j + "'", "broken.gltf", "");
}

TEST_F(CliBadInput, ZeroAreaFacesInPrepare) {
  const std::string p = file("flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 4\nf 1 2 3\n");
  expect_clean_failure("prepare '" + p + "' -o '" + out("p") + "'", "flat.obj", out("p"),
                       "zero area");
  // The same mesh is accepted with the published code's behaviour when asked for.
  const test::RunResult ok =
      test::run_texsal("prepare '" + p + "' --allow-degenerate -o '" + out("p") + "'");
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
}

TEST_F(CliBadInput, CsvLineCountNotFaceCount) {
  const std::string spot = test::corpus_mesh("keenan-crane/spot/spot_textured.obj");
  std::string csv;
  for (int i = 0; i < 5000; ++i) csv += "0.5\n";
  const std::string p = file("short.csv", csv);
  expect_clean_failure("export '" + spot + "' --values '" + p + "' -o '" + out("h.glb") + "'",
                       "short.csv", out("h.glb"), "5856");
}

TEST_F(CliBadInput, UnwritableOutputLeavesNothing) {
  const std::string spot = test::corpus_mesh("keenan-crane/spot/spot_textured.obj");
  const std::string blocker = file("afile", "not a folder");
  expect_clean_failure("export '" + spot + "' -o '" + blocker + "/x.glb'", "afile", "");
}

}  // namespace
}  // namespace texsal
