// The model registry from the command line and the library: unknown names list the valid ones, a
// checkpoint of one model loaded as another names both, a mesh a model's preprocessing cannot
// take is named with the reason (and --skip-bad goes on), and texsal.json records the model.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "support/test_helpers.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/mesh/topology.h"
#include "texsal/nn/checkpoint.h"
#include "texsal/nn/model.h"
#include "texsal/nn/predictor.h"
#include "texsal/saliency/face_values.h"
#include "texsal/texture/network_inputs.h"

namespace fs = std::filesystem;

namespace texsal {
namespace {

// A checkpoint of `model` (geometry stage, width 1, seeded default initialisation): with texsal's
// record when `record`, else as a reference implementation's torch.save(state_dict) would be.
std::string write_checkpoint(const std::string& dir, const std::string& model, bool record) {
  nn::NetworkConfig c;
  c.model = model;
  c.stage = "geometry";
  torch::manual_seed(3);
  const nn::SaliencyModel m = nn::make_model(c);
  StateDict dict = nn::state_dict_of(*m, "");
  if (record) {
    dict.extra_records["texsal.json"] =
        "{\"format\": \"texsal-checkpoint\", \"version\": 1, \"model\": \"" + model +
        "\", \"stage\": \"geometry\", \"network\": " + c.to_json() + "}";
  }
  const std::string path = dir + "/" + model + (record ? "_texsal.pt" : "_reference.pt");
  write_torch_state_dict(path, dict);
  return path;
}

TEST(ModelRegistry, NamesAgreeWithTheTorchFreeList) {
  const auto& names = nn::model_names();
  const auto& registry = nn::model_registry();
  ASSERT_EQ(names.size(), registry.size());
  for (size_t i = 0; i < names.size(); ++i) EXPECT_EQ(names[i], registry[i].name);
  EXPECT_EQ(names.front(), "texmeshnet");
}

TEST(ModelRegistry, UnknownModelListsTheValidNames) {
  nn::NetworkConfig c;
  c.model = "pointnet3";
  try {
    c.validate();
    FAIL() << "no error";
  } catch (const InvalidInputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("unknown model 'pointnet3'"), std::string::npos) << m;
    for (const std::string& n : nn::model_names()) EXPECT_NE(m.find(n), std::string::npos) << n;
  }
  const std::string dir = test::temp_dir("unknown_model");
  const test::RunResult r =
      test::run_texsal("train --dataset '" + dir + "' -o '" + dir + "/run' --model pointnet3");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("unknown model 'pointnet3': use one of texmeshnet, pointnet,"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir + "/run/state"));
}

TEST(ModelRegistry, CheckpointOfOneModelLoadedAsAnotherNamesBoth) {
  const std::string dir = test::temp_dir("wrong_model");
  const std::string mesh = test::corpus_mesh("keenan-crane/spot/spot_triangulated.obj");
  // texsal's own checkpoint records its model: asking for another is an error naming both.
  const std::string own = write_checkpoint(dir, "meshnet", true);
  test::RunResult r = test::run_texsal("predict '" + mesh + "' --weights '" + own +
                                       "' --model pointnet -o '" + dir + "/a.csv'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("a checkpoint of the meshnet model, asked to load as pointnet"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir + "/a.csv"));
  // A reference-format file (no record) of one model given as another: the keys tell which.
  const std::string ref = write_checkpoint(dir, "pointnet", false);
  r = test::run_texsal("predict '" + mesh + "' --weights '" + ref + "' --model meshnet -o '" + dir +
                       "/b.csv'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("holds a pointnet checkpoint, not one of the meshnet model; use --model "
                       "pointnet"),
            std::string::npos)
      << r.err;
  // ... and without --model it is read as the published network, which it is not either.
  r = test::run_texsal("predict '" + mesh + "' --weights '" + ref + "' -o '" + dir + "/c.csv'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("use --model pointnet"), std::string::npos) << r.err;
  // The right model loads and predicts one value per face.
  r = test::run_texsal("predict '" + mesh + "' --weights '" + ref + "' --model pointnet -o '" +
                       dir + "/d.csv'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(read_face_values(dir + "/d.csv").size(), 5856u);
}

// The user's path for a reference code's weights: `texsal predict --model M --weights W.pt` on the
// mesh of each reference vector (tests/data/models/<model>/, torch.save state_dicts of the
// reference code) gives the reference's outputs, clamped at 0 as predict writes every comparison
// model's map, within 1e-4.
TEST(ModelRegistry, PredictWithAReferenceStateDictGivesTheReferenceOutputs) {
  const std::string dir = test::temp_dir("reference_predict");
  const std::string mesh = test::corpus_mesh("keenan-crane/spot/spot_textured.obj");
  const std::vector<std::pair<std::string, std::string>> vectors = {
      {"pointnet", "pointnet"},
      {"pointnet2-ssg", "pointnet2-ssg"},
      {"pointnet2-msg", "pointnet2-msg"},
      {"sal3d", "sal3d"},
      {"meshnet", "meshnet"},
      {"meshnet++", "meshnet/meshnet2"}};
  for (const auto& [model, folder] : vectors) {
    SCOPED_TRACE(model);
    const std::string vec = test::corpus_dir() + "/models/" + folder;
    const std::string weights = test::gunzip_to_temp(vec + "/weights.pt.gz");
    ASSERT_FALSE(weights.empty());
    const std::string out = dir + "/" + folder.substr(folder.rfind('/') + 1) + ".csv";
    const test::RunResult r = test::run_texsal("predict '" + mesh + "' --model " + model +
                                               " --weights '" + weights + "' -o '" + out + "'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const std::vector<float> got = read_face_values(out);
    const std::vector<float> expected = read_face_values(vec + "/expected.csv");
    ASSERT_EQ(got.size(), 5856u);
    ASSERT_EQ(expected.size(), got.size());
    double max_diff = 0;
    size_t positive = 0;
    for (size_t f = 0; f < got.size(); ++f) {
      max_diff = std::max(max_diff, std::abs(static_cast<double>(got[f]) -
                                             std::max(0.0, static_cast<double>(expected[f]))));
      positive += expected[f] > 0;
    }
    std::printf(
        "texsal predict --model %s with the reference weights on Spot: max |texsal - "
        "max(reference, 0)| %.3g (%zu of %zu reference values positive)\n",
        model.c_str(), max_diff, positive, got.size());
    EXPECT_LT(max_diff, 1e-4);
    EXPECT_GT(positive, got.size() / 10);  // the comparison is not of zeros
  }
}

TEST(ModelRegistry, MeshTooSmallForASamplingLevelIsNamedAndSkippable) {
  const std::string dir = test::temp_dir("small_mesh");
  // 320 faces: fewer than pointnet2-ssg's first sampling level (1,024 points).
  const std::string small = dir + "/small.obj";
  save_mesh(test::icosphere(2), small);
  const std::string ref = write_checkpoint(dir, "pointnet2-ssg", false);
  test::RunResult r = test::run_texsal("predict '" + small + "' --weights '" + ref +
                                       "' --model pointnet2-ssg -o '" + dir + "/s.csv'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find(small + ": "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("1024"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("320"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir + "/s.csv"));
  // --skip-bad warns and predicts the meshes that fit.
  const std::string big = test::corpus_mesh("keenan-crane/spot/spot_triangulated.obj");
  r = test::run_texsal("predict '" + small + "' '" + big + "' --weights '" + ref +
                       "' --model pointnet2-ssg --skip-bad -o '" + dir + "/out'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("skipped: " + small), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(dir + "/out/spot_triangulated_saliency.csv"));
  EXPECT_FALSE(fs::exists(dir + "/out/small_saliency.csv"));
}

TEST(ModelRegistry, StageFeatureIsSharedAndOnlyAddsItsOwnParameters) {
  for (const std::string& model : nn::model_names()) {
    if (model == "texmeshnet") continue;
    int64_t counts[3];
    const char* stages[3] = {"geometry", "color", "texture"};
    for (int s = 0; s < 3; ++s) {
      nn::NetworkConfig c;
      c.model = model;
      c.stage = stages[s];
      const nn::SaliencyModel m = nn::make_model(c);
      counts[s] = nn::count_trainable_parameters(*m);
      bool has_stage = false;
      for (const auto& p : m->named_parameters(true)) {
        const std::string& k = p.key();
        has_stage |= k.find("FaceColor_Descriptor") != std::string::npos ||
                     k.find("FaceTex_Descriptor") != std::string::npos;
      }
      EXPECT_EQ(has_stage, s > 0) << model << " " << stages[s];
    }
    // The colour and texture stages add their module and 64 input channels to the head's first
    // layer; both add more than nothing and the texture branch is the larger.
    EXPECT_GT(counts[1], counts[0]) << model;
    EXPECT_GT(counts[2], counts[1]) << model;
  }
}

}  // namespace
}  // namespace texsal
