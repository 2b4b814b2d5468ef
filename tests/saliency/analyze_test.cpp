// `texsal analyze` end to end on a small dataset folder in the published layout, and bad input.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "support/lat_long_sphere.h"
#include "support/test_helpers.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/saliency/face_values.h"
#include "texsal/saliency/geometry_saliency.h"

namespace fs = std::filesystem;

namespace texsal {
namespace {

// ROOT/MeshFile/C/<name>/<name>.obj (+ mtl + png) and ROOT/SaliencyMap/C/<name>.csv for two
// generated textured meshes; the ground truth is the geometric saliency map (so salient faces are
// the curved ones).
std::string make_dataset(const std::string& root) {
  const TexturedMesh a = test::lat_long_sphere(40, 30, 64);
  const TexturedMesh b = test::lat_long_sphere(50, 24, 64);
  int i = 0;
  for (const TexturedMesh* m : {&a, &b}) {
    const std::string name = "mesh" + std::to_string(i++);
    const std::string dir = root + "/MeshFile/C/" + name;
    fs::create_directories(dir);
    save_mesh(*m, dir + "/" + name + ".obj");
    fs::create_directories(root + "/SaliencyMap/C");
    write_face_values(root + "/SaliencyMap/C/" + name + ".csv", geometry_saliency(*m).face);
  }
  return root;
}

int lines(const std::string& s) {
  return static_cast<int>(std::count(s.begin(), s.end(), '\n'));
}

TEST(AnalyzeCli, DatasetJsonAndPlot) {
  const std::string dir = test::temp_dir("analyze");
  const std::string root = make_dataset(dir + "/ds");
  const test::RunResult r = test::run_texsal("analyze --dataset '" + root +
                                             "' --condition C --json --plot '" + dir + "/p.png'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["meshes"].size(), 2u);
  EXPECT_EQ(j["meshes"][0]["name"], "C/mesh0");
  EXPECT_EQ(j["meshes"][0]["faces"], 40 * 29 * 2);
  EXPECT_EQ(j["meshes"][0]["textured"], true);
  ASSERT_EQ(j["pooled"]["curvature"].size(), 3u);
  EXPECT_EQ(j["pooled"]["curvature"][0]["percent"], 10.0);
  for (const auto& m : j["meshes"]) {
    for (const auto& c : m["curvature"]) {
      // Ground truth = geometric saliency: salient faces are clearly more curved.
      EXPECT_GT(c["p_greater"].get<double>(), 0.6) << m["name"];
      EXPECT_LE(c["ci"][0].get<double>(), c["p_greater"].get<double>());
      EXPECT_GE(c["ci"][1].get<double>(), c["p_greater"].get<double>());
      EXPECT_GT(c["mann_whitney"]["auc"].get<double>(), 0.6);
    }
  }
  const double pooled = j["pooled"]["curvature"][1]["p_greater"];
  const double mean = (j["meshes"][0]["curvature"][1]["p_greater"].get<double>() +
                       j["meshes"][1]["curvature"][1]["p_greater"].get<double>()) /
                      2;
  EXPECT_NEAR(pooled, mean, 1e-12);
  // Progress: one line per mesh on stderr.
  EXPECT_EQ(lines(r.err), 2) << r.err;
  const std::string png = test::read_text(dir + "/p.png");
  ASSERT_GT(png.size(), 1000u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  // Without --condition all conditions are read: the same two meshes.
  const test::RunResult all = test::run_texsal("analyze -q --dataset '" + root + "'");
  ASSERT_EQ(all.exit_code, 0) << all.err;
  EXPECT_NE(all.out.find("C/mesh1"), std::string::npos) << all.out;
  EXPECT_NE(all.out.find("pooled (2 meshes)"), std::string::npos) << all.out;
  EXPECT_TRUE(all.err.empty()) << all.err;
}

TEST(AnalyzeCli, SingleMeshWithGt) {
  const std::string dir = test::temp_dir("analyze1");
  const std::string root = make_dataset(dir + "/ds");
  const test::RunResult r =
      test::run_texsal("analyze '" + root + "/MeshFile/C/mesh1/mesh1.obj' --gt '" + root +
                       "/SaliencyMap/C/mesh1.csv' --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["meshes"].size(), 1u);
  EXPECT_EQ(j["meshes"][0]["faces"], 50 * 23 * 2);
  EXPECT_EQ(j["pooled"]["variance"][2]["percent"], 30.0);
  EXPECT_TRUE(r.err.empty()) << r.err;
}

void expect_one_line_failure(const test::RunResult& r, const std::string& must_name,
                             const std::string& needle) {
  EXPECT_NE(r.exit_code, 0);
  EXPECT_LT(r.exit_code, 128) << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_EQ(r.err.rfind("texsal: error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(must_name), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
}

TEST(AnalyzeCli, MissingCsvIsOneClearLine) {
  const std::string dir = test::temp_dir("analyze-bad");
  const std::string root = make_dataset(dir + "/ds");
  fs::remove(root + "/SaliencyMap/C/mesh1.csv");
  const test::RunResult r =
      test::run_texsal("analyze --dataset '" + root + "' --plot '" + dir + "/p.png'");
  expect_one_line_failure(r, "SaliencyMap/C/mesh1.csv", "missing ground truth");
  EXPECT_FALSE(test::file_exists(dir + "/p.png"));
}

TEST(AnalyzeCli, WrongLineCountIsOneClearLine) {
  const std::string dir = test::temp_dir("analyze-bad2");
  const std::string root = make_dataset(dir + "/ds");
  test::write_text(root + "/SaliencyMap/C/mesh0.csv", "0.5\n0.25\n");
  const test::RunResult r =
      test::run_texsal("analyze '" + root + "/MeshFile/C/mesh0/mesh0.obj' --gt '" + root +
                       "/SaliencyMap/C/mesh0.csv' --plot '" + dir + "/p.png'");
  expect_one_line_failure(r, "mesh0.csv", std::to_string(40 * 29 * 2) + " faces");
  EXPECT_FALSE(test::file_exists(dir + "/p.png"));
  // In dataset mode the failing mesh stops the run before any report or plot is written.
  const test::RunResult d =
      test::run_texsal("analyze -q --dataset '" + root + "' --plot '" + dir + "/p.png'");
  expect_one_line_failure(d, "mesh0.csv", "2 values");
  EXPECT_FALSE(test::file_exists(dir + "/p.png"));
  // No such dataset layout.
  expect_one_line_failure(test::run_texsal("analyze --dataset '" + dir + "'"), dir, "MeshFile");
}

}  // namespace
}  // namespace texsal
