// texsal predict without weights: the training-free default on every shared mesh.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "support/test_helpers.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/saliency/face_values.h"

namespace texsal {
namespace {

TEST(PredictClassicalCli, NoOptionsWritesAMapForEverySharedMesh) {
  const std::string dir = test::temp_dir("predict-classical");
  // Every mesh file of the MANIFEST (OBJ, glTF, GLB), in one call through a list file.
  std::string list;
  std::vector<std::pair<std::string, long>> meshes;
  for (const test::ManifestMesh& m : test::manifest_meshes()) {
    const std::string& path = m.path;
    if (path.find("_triangulated") != std::string::npos) continue;  // untextured duplicates
    list += test::corpus_mesh(path) + "\n";
    meshes.push_back({path, 0});
  }
  ASSERT_GE(meshes.size(), 15u);
  test::write_text(dir + "/list.txt", list);
  const test::RunResult r =
      test::run_texsal("predict --list '" + dir + "/list.txt' -o '" + dir + "/out'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const auto& [path, unused] : meshes) {
    const std::string stem = std::filesystem::path(path).stem().string();
    const TexturedMesh mesh = load_mesh(test::corpus_mesh(path), LoadOptions{false, false});
    const std::vector<float> v =
        read_face_values(dir + "/out/" + stem + "_saliency.csv", mesh.num_faces());
    float lo = 1, hi = 0;
    for (float x : v) {
      ASSERT_TRUE(std::isfinite(x)) << path;
      lo = std::min(lo, x);
      hi = std::max(hi, x);
    }
    EXPECT_GE(lo, 0.f) << path;
    EXPECT_LE(hi, 1.f) << path;
    EXPECT_GT(hi - lo, 0.5f) << path << ": the map should span its range";
  }
}

TEST(PredictClassicalCli, MethodsFallbackAndErrors) {
  const std::string dir = test::temp_dir("predict-classical");
  const std::string spot = test::corpus_mesh("keenan-crane/spot/spot_textured.obj");
  test::RunResult r = test::run_texsal("predict '" + spot + "' --method geometry -o '" + dir +
                                       "/g.csv' --export '" + dir + "/g.glb'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(read_face_values(dir + "/g.csv").size(), 5856u);
  EXPECT_EQ(load_mesh(dir + "/g.glb").num_faces(), 5856);
  // The untextured spot: texture falls back to geometry with a warning.
  r = test::run_texsal("predict '" + test::corpus_mesh("keenan-crane/spot/spot_triangulated.obj") +
                       "' --method texture -o '" + dir + "/t.csv'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("warning"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("geometry"), std::string::npos) << r.err;
  r = test::run_texsal("predict '" + spot + "' --method bogus");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("bogus"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace texsal
