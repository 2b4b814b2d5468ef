// texsal predict end to end: the conformance command, several meshes, bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>

#include "support/test_helpers.h"
#include "texsal/saliency/face_values.h"

namespace texsal {
namespace {

const std::string kWeights = test::reference_file("weights.pt");

TEST(PredictCli, SpotEqualsExpectedSaliency) {
  const std::string dir = test::temp_dir("predict");
  const test::RunResult r = test::run_texsal(
      "predict '" + test::corpus_mesh("keenan-crane/spot/spot_textured.obj") + "' --weights '" +
      kWeights + "' -o '" + dir + "/spot.csv' --export '" + dir + "/spot.glb'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<float> got = read_face_values(dir + "/spot.csv", 5856);
  const std::vector<float> want =
      read_face_values(test::reference_file("expected_saliency.csv"), 5856);
  double err = 0;
  for (size_t i = 0; i < got.size(); ++i) err = std::max(err, std::abs(double(got[i]) - want[i]));
  std::printf("texsal predict spot: max abs %.3g vs expected_saliency.csv\n", err);
  EXPECT_LE(err, test::kConformanceTolerance);
  EXPECT_TRUE(test::file_exists(dir + "/spot.glb"));
}

TEST(PredictCli, NetworkCommandsRunInTexsalNnBesideTexsal) {
  // texsal does not link LibTorch: predict --weights and train hand over to texsal-nn. train's
  // help is texsal-nn's real one; a texsal copied away from texsal-nn says what is missing.
  const test::RunResult help = test::run_texsal("train --help");
  ASSERT_EQ(help.exit_code, 0) << help.err;
  EXPECT_NE(help.out.find("--dataset"), std::string::npos) << help.out;
  EXPECT_NE(help.out.find("--resume"), std::string::npos) << help.out;

  const std::string dir = test::temp_dir("predict-alone");
  const std::string alone = dir + "/texsal";
  std::filesystem::copy_file(TEXSAL_BINARY, alone);
  std::filesystem::permissions(alone, std::filesystem::perms::owner_all);
  const std::string out_csv = dir + "/spot.csv";
  const std::string cmd =
      "'" + alone + "' predict '" + test::corpus_mesh("keenan-crane/spot/spot_textured.obj") +
      "' --weights '" + kWeights + "' -o '" + out_csv + "' 2>'" + dir + "/err.txt'";
  const int status = std::system(cmd.c_str());
  EXPECT_NE(status, 0);
  const std::string err = test::read_text(dir + "/err.txt");
  EXPECT_NE(err.find("texsal-nn"), std::string::npos) << err;
  EXPECT_NE(err.find("cannot start"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_FALSE(test::file_exists(out_csv));
  // Without the network the same copy works: the training-free default needs no LibTorch.
  const std::string classical = "'" + alone + "' predict '" +
                                test::corpus_mesh("keenan-crane/spot/spot_textured.obj") +
                                "' -o '" + out_csv + "' 2>/dev/null";
  EXPECT_EQ(std::system(classical.c_str()), 0);
  EXPECT_EQ(read_face_values(out_csv, 5856).size(), 5856u);
}

TEST(PredictCli, SeveralMeshesFromAListIntoAFolder) {
  const std::string dir = test::temp_dir("predict");
  test::write_text(dir + "/list.txt",
                   "# meshes\n" + test::corpus_mesh("keenan-crane/spot/spot_textured.obj") + "\n" +
                       test::corpus_mesh("gltf-sample-assets/Duck/Duck.glb") + "\n");
  const test::RunResult r = test::run_texsal("predict --list '" + dir + "/list.txt' --weights '" +
                                             kWeights + "' -o '" + dir + "/out'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(read_face_values(dir + "/out/spot_textured_saliency.csv").size(), 5856u);
  const std::vector<float> duck = read_face_values(dir + "/out/Duck_saliency.csv", 4212);
  // Sigmoid outputs (random weights saturate some faces to 0.000000 in %.6f), not constant.
  for (float v : duck) {
    ASSERT_GE(v, 0.f);
    ASSERT_LE(v, 1.f);
  }
  EXPECT_GT(
      *std::max_element(duck.begin(), duck.end()) - *std::min_element(duck.begin(), duck.end()),
      0.1f);
  EXPECT_NE(r.err.find("2/2"), std::string::npos) << r.err;  // the progress bar
}

TEST(PredictCli, OpenMeshWarnsAboutThePaddingRule) {
  const std::string dir = test::temp_dir("predict");
  test::write_text(dir + "/quad.mtl", "newmtl m\nKd 1 1 1\nmap_Kd tex.png\n");
  test::write_text(dir + "/tex.png",
                   test::read_text(test::corpus_mesh("keenan-crane/spot/spot_texture.png")));
  test::write_text(dir + "/quad.obj",
                   "mtllib quad.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\n"
                   "vt 0 1\nusemtl m\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n");
  const test::RunResult r = test::run_texsal("predict '" + dir + "/quad.obj' --weights '" +
                                             kWeights + "' -o '" + dir + "/q.csv'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(read_face_values(dir + "/q.csv").size(), 2u);
  EXPECT_NE(r.err.find("not a closed 2-manifold (4 boundary"), std::string::npos) << r.err;
}

void expect_one_line_error(const std::string& args, const std::string& needle) {
  const test::RunResult r = test::run_texsal(args);
  EXPECT_NE(r.exit_code, 0) << args;
  EXPECT_LT(r.exit_code, 128) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
}

TEST(PredictCli, BadInput) {
  const std::string spot = test::corpus_mesh("keenan-crane/spot/spot_textured.obj");
  const std::string dir = test::temp_dir("predict");
  expect_one_line_error("predict '" + spot + "' --method network", "--weights");
  const std::string half = dir + "/half.pt";
  const std::string bytes = test::read_text(kWeights);
  test::write_text(half, bytes.substr(0, bytes.size() / 3));
  expect_one_line_error("predict '" + spot + "' --weights '" + half + "' -o '" + dir + "/x.csv'",
                        "half.pt");
  EXPECT_FALSE(test::file_exists(dir + "/x.csv"));
  // No texture coordinates: the untextured original of spot.
  expect_one_line_error("predict '" + test::corpus_mesh("keenan-crane/spot/spot_triangulated.obj") +
                            "' --weights '" + kWeights + "'",
                        "texture");
  expect_one_line_error("predict '" + spot + "' --weights '" + kWeights + "' --device cuda",
                        "cuda");
}

}  // namespace
}  // namespace texsal
