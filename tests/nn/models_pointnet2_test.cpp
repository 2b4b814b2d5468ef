// The PointNet++ comparison models (pointnet2-ssg, pointnet2-msg, sal3d): parameter counts of the
// reference codes, packed batches against single meshes, weight compatibility with the reference
// code (tests/data/models/<model>/, written by tests/gen/gen_pointnet2.py) and preprocessing
// errors.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>

#include "model_test_util.h"
#include "support/test_helpers.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/nn/checkpoint.h"
#include "texsal/nn/model.h"
#include "texsal/nn/torch_archive.h"
#include "texsal/texture/network_inputs.h"

namespace texsal::nn {
namespace {

using test_util::batch_of;
using test_util::config_for;
using test_util::inputs_of;
using test_util::read_column;

// Two meshes of different face counts, both with at least 1,024 faces.
const NetworkInputs& sphere_inputs() {
  static const NetworkInputs in = inputs_of(test::icosphere(3));  // 1,280 faces
  return in;
}
const NetworkInputs& strip_inputs() {
  static const NetworkInputs in = inputs_of(test::open_strip(520));  // 1,040 faces
  return in;
}

// Trainable parameters per top-level submodule; the head (conv1, bn1, conv2) as "head".
std::map<std::string, int64_t> parameters_by_part(const torch::nn::Module& net) {
  std::map<std::string, int64_t> parts;
  for (const auto& p : net.named_parameters(true)) {
    if (!p.value().requires_grad()) continue;
    std::string part = p.key().substr(0, p.key().find('.'));
    if (part == "conv1" || part == "bn1" || part == "conv2") part = "head";
    parts[part] += p.value().numel();
  }
  return parts;
}

struct CountCase {
  std::string model;
  int64_t total;
  std::map<std::string, int64_t> parts;
};

// The figures of the reference codes at C = 6 ([xyz, normal]), width 1, geometry stage;
// tests/gen/gen_pointnet2.py records the reference's own total in info.json.
const std::vector<CountCase>& count_cases() {
  static const std::vector<CountCase> cases = {
      {"pointnet2-ssg",
       966625,
       {{"sa1", 3744},
        {"sa2", 17344},
        {"sa3", 67456},
        {"sa4", 265984},
        {"fp4", 263680},
        {"fp3", 165376},
        {"fp2", 115840},
        {"fp1", 50304},
        {"head", 16897}}},
      {"pointnet2-msg",
       1881577,
       {{"sa1", 4848},
        {"sa2", 45024},
        {"sa3", 220312},
        {"sa4", 761728},
        {"fp4", 460288},
        {"fp3", 198144},
        {"fp2", 124032},
        {"fp1", 50304},
        {"head", 16897}}},
      {"sal3d",
       1398913,
       {{"pt_sa1", 13184},
        {"pt_sa2", 66944},
        {"pt_sa3", 725248},
        {"pt_fp1", 394240},
        {"pt_fp2", 131840},
        {"pt_fp3", 50688},
        {"head", 16769}}},
  };
  return cases;
}

TEST(PointNet2Models, ParameterCountsAreTheReferences) {
  for (const CountCase& c : count_cases()) {
    SCOPED_TRACE(c.model);
    const SaliencyModel net = make_model(config_for(c.model));
    const int64_t total = count_trainable_parameters(*net);
    std::printf("%s: %lld trainable parameters (", c.model.c_str(), static_cast<long long>(total));
    const auto parts = parameters_by_part(*net);
    for (const auto& [name, n] : parts) std::printf(" %s %lld", name.c_str(), (long long)n);
    std::printf(" )\n");
    EXPECT_EQ(total, c.total);
    EXPECT_EQ(parts, c.parts);
  }
}

TEST(PointNet2Models, XyzOnlyInputsDropTheNormalChannels) {
  // point_features "xyz" (C = 3): the first convolution of each sa1 branch takes 3 fewer inputs,
  // and sal3d's last feature propagation gets xyz alone as its skip (3 fewer inputs again).
  const std::vector<std::pair<std::string, int64_t>> cases = {
      {"pointnet2-ssg", 966625 - 3 * 32},
      {"pointnet2-msg", 1881577 - 3 * 16 - 3 * 32},
      {"sal3d", 1398913 - 3 * 64 - 3 * 128}};
  for (const auto& [model, count] : cases) {
    SCOPED_TRACE(model);
    NetworkConfig config = config_for(model);
    config.point_features = "xyz";
    EXPECT_EQ(count_trainable_parameters(*make_model(config)), count);
    config.width = 0.25;
    const SaliencyModel net = make_model(config);
    net->eval();
    torch::NoGradGuard no_grad;
    const torch::Tensor out = net->forward_batch(batch_of(sphere_inputs(), config));
    ASSERT_EQ(out.sizes(), (std::vector<int64_t>{1, 1280}));
    EXPECT_TRUE(torch::isfinite(out).all().item<bool>());
  }
}

TEST(PointNet2Models, StageFeatureJoinsBeforeTheHead) {
  // At "color" the shared stage module adds its encoder and 64 input channels to conv1.
  for (const CountCase& c : count_cases()) {
    SCOPED_TRACE(c.model);
    const SaliencyModel geometry = make_model(config_for(c.model));
    const SaliencyModel color = make_model(config_for(c.model, "color"));
    const auto parts = parameters_by_part(*color);
    const int64_t stage = parts.count("stage") ? parts.at("stage") : 0;
    EXPECT_GT(stage, 0);
    EXPECT_EQ(count_trainable_parameters(*color),
              count_trainable_parameters(*geometry) + stage + 64 * 128);
    EXPECT_EQ(parameters_by_part(*geometry).count("stage"), 0u);
  }
}

TEST(PointNet2Models, PackedBatchEqualsSeparateMeshes) {
  for (const std::string model : {"pointnet2-ssg", "pointnet2-msg", "sal3d"}) {
    for (const std::string stage : {"geometry", "color"}) {
      SCOPED_TRACE(model + " " + stage);
      torch::manual_seed(3);
      const NetworkConfig config = config_for(model, stage, 0.25);
      const SaliencyModel net = make_model(config);
      const ModelBatch a = batch_of(sphere_inputs(), config);
      const ModelBatch b = batch_of(strip_inputs(), config);
      const ModelBatch ab = test_util::packed_batch_of(sphere_inputs(), strip_inputs(), config);
      torch::NoGradGuard no_grad;
      // sal3d ends in a ReLU: a positive output bias keeps its outputs from all being 0.
      for (auto& p : net->named_parameters())
        if (p.key() == "conv2.bias") p.value().fill_(1.0);
      net->train();  // BatchNorm over both meshes' points, dropout
      const torch::Tensor trained = net->forward_batch(ab);
      ASSERT_EQ(trained.sizes(), (std::vector<int64_t>{1, 1280 + 1040}));
      EXPECT_TRUE(torch::isfinite(trained).all().item<bool>());
      net->eval();
      const torch::Tensor packed = net->forward_batch(ab);
      ASSERT_EQ(packed.sizes(), (std::vector<int64_t>{1, 1280 + 1040}));
      EXPECT_TRUE(torch::isfinite(packed).all().item<bool>());
      const torch::Tensor separate = torch::cat({net->forward_batch(a), net->forward_batch(b)}, 1);
      EXPECT_LT((packed - separate).abs().max().item<double>(), 1e-5);
      EXPECT_GT(packed.std().item<double>(), 0.0);
    }
  }
}

TEST(PointNet2Models, GradientsReachEveryParameter) {
  // The 1x1 convolutions call oneDNN directly: its autograd must reach every layer.
  for (const std::string model : {"pointnet2-ssg", "pointnet2-msg", "sal3d"}) {
    SCOPED_TRACE(model);
    torch::manual_seed(5);
    const NetworkConfig config = config_for(model, "color", 0.25);
    const SaliencyModel net = make_model(config);
    {
      torch::NoGradGuard no_grad;  // sal3d's output ReLU: keep outputs (and gradients) alive
      for (auto& p : net->named_parameters())
        if (p.key() == "conv2.bias") p.value().fill_(1.0);
    }
    net->train();
    const torch::Tensor out = net->forward_batch(batch_of(sphere_inputs(), config));
    out.square().mean().backward();
    for (const auto& p : net->named_parameters()) {
      SCOPED_TRACE(p.key());
      ASSERT_TRUE(p.value().grad().defined());
      EXPECT_TRUE(torch::isfinite(p.value().grad()).all().item<bool>());
      // The untextured sphere has one colour: the stage encoder's BatchNorm scales get none.
      if (p.key().rfind("stage.", 0) != 0) {
        EXPECT_GT(p.value().grad().abs().sum().item<double>(), 0.0);
      }
    }
  }
}

// The reference code's torch.save state_dict loads as it is and gives the reference's outputs.
void expect_reference_outputs(const std::string& model) {
  const std::string dir = test::corpus_dir() + "/models/" + model + "/";
  const std::string weights = test::gunzip_to_temp(dir + "weights.pt.gz");
  ASSERT_FALSE(weights.empty());
  const TexturedMesh mesh = load_mesh(test::corpus_mesh("keenan-crane/spot/spot_textured.obj"));
  const NetworkInputs in = inputs_of(mesh);
  const NetworkConfig config = config_for(model);
  const SaliencyModel net = make_model(config);
  load_state_dict(*net, read_torch_state_dict(weights), weights, model);
  net->eval();
  torch::NoGradGuard no_grad;
  const torch::Tensor out = net->forward_batch(batch_of(in, config)).contiguous();
  const std::vector<double> expected = read_column(dir + "expected.csv");
  ASSERT_EQ(static_cast<int64_t>(expected.size()), in.num_faces);
  ASSERT_EQ(out.numel(), in.num_faces);
  const float* o = out.data_ptr<float>();
  double max_diff = 0, max_ref = 0;
  for (size_t i = 0; i < expected.size(); ++i) {
    max_diff = std::max(max_diff, std::abs(o[i] - expected[i]));
    max_ref = std::max(max_ref, std::abs(expected[i]));
  }
  std::printf("%s on spot (%lld faces): max |texsal - reference| = %.3g (outputs up to %.3g)\n",
              model.c_str(), static_cast<long long>(in.num_faces), max_diff, max_ref);
  EXPECT_LT(max_diff, 1e-4);
}

TEST(PointNet2Models, Pointnet2SsgMatchesTheReference) {
  expect_reference_outputs("pointnet2-ssg");
}
TEST(PointNet2Models, Pointnet2MsgMatchesTheReference) {
  expect_reference_outputs("pointnet2-msg");
}
TEST(PointNet2Models, Sal3dMatchesTheReference) {
  expect_reference_outputs("sal3d");
}

TEST(PointNet2Models, TooFewFacesSayWhy) {
  const NetworkInputs in = inputs_of(test::icosphere(2));  // 320 faces
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"pointnet2-ssg",
       "pointnet2-ssg needs at least 1024 faces for its first sampling level; this mesh has 320"},
      {"pointnet2-msg",
       "pointnet2-msg needs at least 1024 faces for its first sampling level; this mesh has 320"},
      {"sal3d", "sal3d needs at least 512 faces for its first sampling level; this mesh has 320"},
  };
  for (const auto& [model, message] : cases) {
    SCOPED_TRACE(model);
    try {
      prepare_model_inputs(in, config_for(model));
      ADD_FAILURE() << "no error";
    } catch (const InvalidInputError& e) {
      EXPECT_EQ(std::string(e.what()), message);
    }
  }
}

TEST(PointNet2Models, ABatchWithoutTheModelsPreprocessingIsAnError) {
  const NetworkConfig ssg = config_for("pointnet2-ssg", "geometry", 0.25);
  const SaliencyModel net = make_model(ssg);
  ModelBatch batch = single_mesh_batch(sphere_inputs(), ssg, false, nullptr);
  EXPECT_THROW(net->forward_batch(batch), Error);
  // Prepared for another model (same levels, other radii).
  batch.prep[0] = prepare_model_inputs(sphere_inputs(), config_for("pointnet2-msg"));
  EXPECT_THROW(net->forward_batch(batch), Error);
}

}  // namespace
}  // namespace texsal::nn
