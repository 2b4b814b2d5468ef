// `texsal eval` end to end: files, folders, fixations, meshes (area weighting and line-count
// checks), the dataset layout, and bad input giving one clear line with exit 1.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "support/test_helpers.h"
#include "texsal/mesh/mesh_io.h"

namespace fs = std::filesystem;

namespace texsal {
namespace {

std::string q(const std::string& s) {
  return "'" + s + "'";
}

int lines(const std::string& s) {
  return static_cast<int>(std::count(s.begin(), s.end(), '\n'));
}

void expect_one_line_failure(const test::RunResult& r, const std::string& needle) {
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_EQ(r.err.rfind("texsal: error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
}

TEST(EvalCli, FilesHandComputedCc) {
  const std::string dir = test::temp_dir("eval-files");
  const std::string p = test::write_text(dir + "/p.csv", "1\n2\n3\n4\n");
  const std::string g = test::write_text(dir + "/g.csv", "1\n3\n2\n4\n");
  const test::RunResult r = test::run_texsal("eval --pred " + q(p) + " --gt " + q(g) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["meshes"].size(), 1u);
  EXPECT_EQ(j["meshes"][0]["name"], "p");
  EXPECT_EQ(j["meshes"][0]["faces"], 4);
  // CC = 4 / sqrt(5 * 5) (see evaluation_test.cpp), SE = 2 / 4.
  EXPECT_NEAR(j["meshes"][0]["metrics"]["cc"]["value"].get<double>(), 0.8, 1e-6);
  EXPECT_EQ(j["meshes"][0]["metrics"]["cc"]["defined"], true);
  EXPECT_NEAR(j["mean"]["cc"]["value"].get<double>(), 0.8, 1e-6);
  EXPECT_NEAR(j["mean"]["se_pooled"].get<double>(), 0.5, 1e-6);
  EXPECT_NEAR(j["mean"]["sim"]["value"].get<double>(), 5.0 / 6, 1e-6);
  EXPECT_FALSE(j["mean"].contains("nss"));
  EXPECT_EQ(j["options"]["seed"], 0);
  // The table: one row per mesh and the mean; --markdown adds the paper's table.
  const test::RunResult t =
      test::run_texsal("eval --pred " + q(p) + " --gt " + q(g) + " --markdown --label Texture");
  ASSERT_EQ(t.exit_code, 0) << t.err;
  EXPECT_NE(t.out.find("mean (1 meshes)"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("| Texture | 0.8000 | 0.8333 |"), std::string::npos) << t.out;
}

TEST(EvalCli, ConstantMapWarnsAndGivesDefinedValue) {
  const std::string dir = test::temp_dir("eval-const");
  const std::string p = test::write_text(dir + "/p.csv", "0.5\n0.5\n0.5\n0.5\n");
  const std::string g = test::write_text(dir + "/g.csv", "1\n3\n2\n4\n");
  const test::RunResult r = test::run_texsal("eval --pred " + q(p) + " --gt " + q(g) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("texsal: warning: p: CC: "), std::string::npos) << r.err;
  EXPECT_EQ(r.out.find("nan"), std::string::npos) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["meshes"][0]["metrics"]["cc"]["value"].get<double>(), 0.0);
  EXPECT_EQ(j["meshes"][0]["metrics"]["cc"]["defined"], false);
  EXPECT_EQ(j["mean"]["cc"]["undefined"], 1);
  EXPECT_FALSE(j["warnings"].empty());
  // -q silences the warnings.
  const test::RunResult quiet = test::run_texsal("eval -q --pred " + q(p) + " --gt " + q(g));
  ASSERT_EQ(quiet.exit_code, 0);
  EXPECT_TRUE(quiet.err.empty()) << quiet.err;
}

TEST(EvalCli, WrongLengthIsOneClearLine) {
  const std::string dir = test::temp_dir("eval-len");
  const std::string p = test::write_text(dir + "/p.csv", "1\n2\n3\n");
  const std::string g = test::write_text(dir + "/g.csv", "1\n3\n2\n4\n");
  const std::string out = dir + "/out.json";
  const test::RunResult r =
      test::run_texsal("eval --pred " + q(p) + " --gt " + q(g) + " -o " + q(out));
  expect_one_line_failure(r, p + ": 3 values but the ground truth " + g + " has 4");
  EXPECT_FALSE(test::file_exists(out));
  // Against a mesh: the tetrahedron has 4 faces, the prediction 3 lines.
  const std::string mesh = dir + "/tet.obj";
  save_mesh(test::tetrahedron(), mesh);
  expect_one_line_failure(
      test::run_texsal("eval --pred " + q(p) + " --gt " + q(g) + " --mesh " + q(mesh)),
      p + ": 3 values but the mesh has 4 faces");
  // A file and a folder.
  expect_one_line_failure(test::run_texsal("eval --pred " + q(p) + " --gt " + q(dir)),
                          "give two files or two folders");
}

TEST(EvalCli, MeshGivesAreaWeightedVariants) {
  const std::string dir = test::temp_dir("eval-mesh");
  const std::string p = test::write_text(dir + "/p.csv", "1\n2\n3\n4\n");
  const std::string g = test::write_text(dir + "/g.csv", "1\n3\n2\n4\n");
  const std::string mesh = dir + "/tet.obj";
  save_mesh(test::tetrahedron(), mesh);  // regular: equal areas
  const std::string out = dir + "/sub/out.json";
  const test::RunResult r = test::run_texsal("eval --pred " + q(p) + " --gt " + q(g) + " --mesh " +
                                             q(mesh) + " -o " + q(out));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("area-weighted"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("wrote " + out), std::string::npos) << r.out;
  const nlohmann::json j = nlohmann::json::parse(test::read_text(out));
  EXPECT_NEAR(j["meshes"][0]["area_weighted"]["cc"]["value"].get<double>(), 0.8, 1e-5);
  EXPECT_NEAR(j["mean_area_weighted"]["se"]["value"].get<double>(), 0.5, 1e-5);
}

TEST(EvalCli, FoldersMatchedByName) {
  const std::string dir = test::temp_dir("eval-dirs");
  test::write_text(dir + "/pred/a.csv", "1\n2\n3\n4\n");
  test::write_text(dir + "/pred/b.csv", "0.1\n0.9\n0.2\n");
  test::write_text(dir + "/gt/a.csv", "1\n3\n2\n4\n");
  test::write_text(dir + "/gt/b.csv", "0\n1\n0\n");
  test::write_text(dir + "/fix/a.csv", "0\n0\n0\n1\n");
  test::write_text(dir + "/fix/b.csv", "0\n1\n0\n");
  const std::string base =
      "eval --pred " + q(dir + "/pred") + " --gt " + q(dir + "/gt") + " --seed 3";
  const test::RunResult r = test::run_texsal(base + " --fixations " + q(dir + "/fix") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["meshes"].size(), 2u);
  EXPECT_EQ(j["meshes"][0]["name"], "a");
  EXPECT_EQ(j["meshes"][1]["name"], "b");
  EXPECT_EQ(j["meshes"][1]["faces"], 3);
  EXPECT_EQ(j["label"], "pred");
  for (const char* k : {"cc", "sim", "kld", "se", "nss", "auc_judd", "auc_borji"}) {
    EXPECT_EQ(j["mean"][k]["meshes"], 2) << k;
  }
  // b predicts its one fixated face highest: AUC-Judd 1.
  EXPECT_NEAR(j["meshes"][1]["metrics"]["auc_judd"]["value"].get<double>(), 1.0, 1e-6);
  // Pooled SE over 7 faces: (4 * 0.5 + 3 * (0.01 + 0.01 + 0.04) / 3) / 7.
  EXPECT_NEAR(j["mean"]["se_pooled"].get<double>(), (2.0 + 0.06) / 7, 1e-6);
  // Same seed, same result.
  const test::RunResult again =
      test::run_texsal(base + " --fixations " + q(dir + "/fix") + " --json");
  EXPECT_EQ(again.out, r.out);
  // An unmatched file is an error naming it, or a warning with --allow-unmatched.
  test::write_text(dir + "/pred/c.csv", "1\n2\n");
  expect_one_line_failure(test::run_texsal(base), dir + "/pred/c.csv: no ground truth");
  const test::RunResult skip = test::run_texsal(base + " --allow-unmatched --json");
  ASSERT_EQ(skip.exit_code, 0) << skip.err;
  EXPECT_NE(skip.err.find("c.csv: no ground truth"), std::string::npos) << skip.err;
  EXPECT_EQ(nlohmann::json::parse(skip.out)["meshes"].size(), 2u);
  fs::remove(dir + "/pred/c.csv");
  fs::remove(dir + "/pred/b.csv");
  expect_one_line_failure(test::run_texsal(base), dir + "/gt/b.csv: no prediction");
  // A missing fixation map.
  test::write_text(dir + "/pred/b.csv", "0.1\n0.9\n0.2\n");
  fs::remove(dir + "/fix/b.csv");
  expect_one_line_failure(test::run_texsal(base + " --fixations " + q(dir + "/fix")),
                          dir + "/fix/b.csv: missing fixation map");
}

TEST(EvalCli, FoldersWithMeshes) {
  const std::string dir = test::temp_dir("eval-meshes");
  save_mesh(test::tetrahedron(), dir + "/meshes/Tet/tet.obj");
  save_mesh(test::cube(), dir + "/meshes/Box/box.obj");
  test::write_text(dir + "/pred/tet.csv", "1\n2\n3\n4\n");
  test::write_text(dir + "/gt/tet.csv", "1\n3\n2\n4\n");
  std::string pc, gc;
  for (int i = 0; i < 12; ++i) {
    pc += std::to_string(i % 3) + "\n";
    gc += std::to_string((i * 5) % 7) + "\n";
  }
  test::write_text(dir + "/pred/box.csv", pc);
  test::write_text(dir + "/gt/box.csv", gc);
  const std::string base = "eval --pred " + q(dir + "/pred") + " --gt " + q(dir + "/gt") +
                           " --meshes " + q(dir + "/meshes");
  const test::RunResult r = test::run_texsal(base + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["meshes"].size(), 2u);
  EXPECT_TRUE(j["meshes"][0].contains("area_weighted"));
  EXPECT_TRUE(j.contains("mean_area_weighted"));
  // The cube's faces all have area 1/2: weighted = unweighted.
  EXPECT_NEAR(j["meshes"][0]["area_weighted"]["cc"]["value"].get<double>(),
              j["meshes"][0]["metrics"]["cc"]["value"].get<double>(), 1e-5);
  // A CSV not matching its mesh's face count.
  test::write_text(dir + "/gt/box.csv", "1\n2\n");
  expect_one_line_failure(test::run_texsal(base), "box.csv: 2 values but the mesh has 12 faces");
  // A CSV without a mesh.
  test::write_text(dir + "/gt/box.csv", gc);
  fs::remove_all(dir + "/meshes/Box");
  expect_one_line_failure(test::run_texsal(base), "no mesh named box");
}

TEST(EvalCli, DatasetLayout) {
  const std::string dir = test::temp_dir("eval-ds");
  const std::string root = dir + "/ColorMesh";
  const std::vector<std::string> names{"A", "B", "C"};
  for (const std::string& n : names) {
    save_mesh(test::tetrahedron(), root + "/MeshFile/rgb_texture/" + n + "/" + n + ".obj");
    test::write_text(root + "/SaliencyMap/non_texture/" + n + ".csv", "1\n3\n2\n4\n");
    test::write_text(dir + "/pred/" + n + ".csv", "1\n2\n3\n4\n");
  }
  test::write_text(root + "/FixationMap/C.csv", "0\n0\n0\n1\n");
  const std::string split =
      test::write_text(dir + "/paths_dataset_tex.txt",
                       "/home/kaiwei/Dataset/ColorMesh/MeshFile/rgb_texture/C/C.obj\n"
                       "/home/kaiwei/Dataset/ColorMesh/MeshFile/rgb_texture/A/A.obj\n"
                       "/home/kaiwei/Dataset/ColorMesh/MeshFile/rgb_texture/B/B.obj\n");
  const std::string base = "eval --dataset " + q(root) + " --pred " + q(dir + "/pred") +
                           " --target-condition non_texture --json";
  // 3 * 0.8 = 2.4 -> 2 train (C, A), 1 test (B).
  test::RunResult r = test::run_texsal(base + " --split " + q(split) + " --subset test");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["meshes"].size(), 1u);
  EXPECT_EQ(j["meshes"][0]["name"], "B");
  EXPECT_TRUE(j["meshes"][0].contains("area_weighted"));
  r = test::run_texsal(base + " --split " + q(split));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["meshes"].size(), 3u);
  EXPECT_EQ(j["meshes"][0]["name"], "C");
  EXPECT_EQ(j["meshes"][0]["has_fixations"], true);
  EXPECT_EQ(j["meshes"][1]["has_fixations"], false);
  EXPECT_EQ(j["mean"]["nss"]["meshes"], 1);
  EXPECT_NEAR(j["mean"]["cc"]["value"].get<double>(), 0.8, 1e-6);
  // Missing ground truth (the default target is the mesh's own condition, rgb_texture).
  expect_one_line_failure(
      test::run_texsal("eval --dataset " + q(root) + " --pred " + q(dir + "/pred")),
      "SaliencyMap/rgb_texture/A.csv: missing ground truth");
  // Missing prediction.
  fs::remove(dir + "/pred/A.csv");
  expect_one_line_failure(test::run_texsal(base), dir + "/pred/A.csv: no prediction for");
}

}  // namespace
}  // namespace texsal
