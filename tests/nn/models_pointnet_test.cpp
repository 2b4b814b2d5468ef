// The "pointnet" comparison model (nn/models/pointnet.cpp): the reference's parameter counts and
// state_dict names, packed batches, the stages, and weight compatibility with the reference code
// (tests/data/models/pointnet, made by tests/gen/gen_pointnet.py from
// yanx27/Pointnet_Pointnet2_pytorch).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <set>
#include <string>
#include <vector>

#include "model_test_util.h"
#include "support/test_helpers.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/npy.h"
#include "texsal/mesh/topology.h"
#include "texsal/nn/checkpoint.h"
#include "texsal/nn/model.h"
#include "texsal/nn/torch_archive.h"
#include "texsal/saliency/face_values.h"
#include "texsal/texture/network_inputs.h"

namespace texsal {
namespace {

nn::NetworkConfig pointnet_config(const std::string& stage = "geometry",
                                  const std::string& point_features = "normal") {
  nn::NetworkConfig c;
  c.model = "pointnet";
  c.stage = stage;
  c.point_features = point_features;
  return c;
}

using nn::test_util::inputs_of;

double max_abs_diff(const torch::Tensor& a, const torch::Tensor& b) {
  return (a.to(torch::kFloat64) - b.to(torch::kFloat64)).abs().max().item<double>();
}

// Loads a state dict by name (1:1, no prefix), requiring exactly the model's keys and shapes.
void load_exactly(torch::nn::Module& model, const StateDict& dict) {
  std::set<std::string> file_keys, model_keys;
  for (const ArchiveTensor& t : dict.tensors) file_keys.insert(t.name);
  torch::NoGradGuard no_grad;
  auto copy_in = [&](const std::string& name, torch::Tensor& target) {
    model_keys.insert(name);
    const ArchiveTensor* t = dict.find(name);
    ASSERT_NE(t, nullptr) << name << " missing from the file";
    const torch::Tensor v = nn::to_tensor(*t);
    ASSERT_EQ(v.sizes(), target.sizes()) << name;
    target.copy_(v);
  };
  for (auto& p : model.named_parameters()) copy_in(p.key(), p.value());
  for (auto& b : model.named_buffers()) copy_in(b.key(), b.value());
  EXPECT_EQ(file_keys, model_keys);
}

TEST(PointNet, ParameterCountsAreTheReferences) {
  // yanx27 get_model(1) with PointNetEncoder(channel=C): STN3d 803,273, encoder convs 143,296,
  // feature T-Net 1,857,344, head 723,713 at C = 6; each input channel fewer removes 128 (the
  // first convs of STN3d and of the encoder, 64 outputs each).
  const int64_t normal = nn::count_trainable_parameters(*nn::make_model(pointnet_config()));
  const int64_t xyz =
      nn::count_trainable_parameters(*nn::make_model(pointnet_config("geometry", "xyz")));
  const int64_t color = nn::count_trainable_parameters(*nn::make_model(pointnet_config("color")));
  std::printf("pointnet trainable parameters: C=6 %lld, C=3 %lld, C=6 at the color stage %lld\n",
              static_cast<long long>(normal), static_cast<long long>(xyz),
              static_cast<long long>(color));
  EXPECT_EQ(normal, 3527626);
  EXPECT_EQ(xyz, 3527242);
  // The colour encoder (3 -> 64 -> 64 with BN) plus 64 more inputs of the head's first conv.
  nn::StageFeature stage(pointnet_config("color"));
  EXPECT_EQ(color, normal + nn::count_trainable_parameters(*stage) + 64 * 512);
}

TEST(PointNet, StateDictNamesAreTheReferences) {
  const nn::SaliencyModel model = nn::make_model(pointnet_config());
  std::set<std::string> names;
  for (const auto& p : model->named_parameters()) names.insert(p.key());
  for (const auto& b : model->named_buffers()) names.insert(b.key());
  for (const char* name :
       {"feat.stn.conv1.weight", "feat.stn.fc3.bias", "feat.stn.bn5.running_var",
        "feat.conv3.weight", "feat.bn3.num_batches_tracked", "feat.fstn.fc3.weight", "conv1.weight",
        "conv4.bias", "bn3.running_mean"})
    EXPECT_TRUE(names.count(name)) << name;
  for (const std::string& n : names) EXPECT_EQ(n.find("stage"), std::string::npos) << n;
  const auto params = model->named_parameters();
  EXPECT_EQ(params["feat.stn.fc3.weight"].sizes(), (std::vector<int64_t>{9, 256}));
  EXPECT_EQ(params["feat.fstn.fc3.weight"].sizes(), (std::vector<int64_t>{4096, 256}));
  EXPECT_EQ(params["conv1.weight"].sizes(), (std::vector<int64_t>{512, 1088, 1}));
  EXPECT_EQ(params["conv4.weight"].sizes(), (std::vector<int64_t>{1, 128, 1}));
}

TEST(PointNet, PackedBatchEqualsTheMeshesRunSeparately) {
  torch::manual_seed(3);
  nn::NetworkConfig config = pointnet_config("color");
  config.width = 0.25;
  const nn::SaliencyModel model = nn::make_model(config);
  const NetworkInputs ia = inputs_of(test::icosphere(2)), ib = inputs_of(test::cube());
  const nn::ModelBatch a = nn::single_mesh_batch(ia, config, false);
  const nn::ModelBatch b = nn::single_mesh_batch(ib, config, false);
  const nn::ModelBatch ab = nn::test_util::packed_batch_of(ia, ib, config);
  // Training steps move the running statistics away from (0, 1), so eval mode is not trivial.
  model->train();
  {
    torch::NoGradGuard no_grad;
    for (int i = 0; i < 3; ++i) model->forward_batch(ab);
  }
  model->eval();
  torch::NoGradGuard no_grad;
  const torch::Tensor both = model->forward_batch(ab);
  ASSERT_EQ(both.sizes(), (std::vector<int64_t>{1, 320 + 12}));
  EXPECT_TRUE(torch::isfinite(both).all().item<bool>());
  const torch::Tensor separate = torch::cat({model->forward_batch(a), model->forward_batch(b)}, 1);
  const double diff = max_abs_diff(both, separate);
  std::printf("packed vs separate max abs difference %.3g (output std %.3g)\n", diff,
              both.std().item<double>());
  EXPECT_LE(diff, 1e-6 * both.abs().max().item<double>());
  EXPECT_GT(both.std().item<double>(), 1e-3);  // per-face values, not a constant
}

TEST(PointNet, OneMeshTrainsAndTheTNetFcStatisticsStayPut) {
  torch::manual_seed(4);
  nn::NetworkConfig config = pointnet_config("geometry", "xyz");
  config.width = 0.25;
  const nn::SaliencyModel model = nn::make_model(config);
  const nn::ModelBatch one = nn::single_mesh_batch(inputs_of(test::icosphere(1)), config, false);
  const auto buffers = model->named_buffers();
  const torch::Tensor fc_mean = buffers["feat.stn.bn4.running_mean"].clone();
  const torch::Tensor conv_mean = buffers["feat.stn.bn1.running_mean"].clone();
  model->train();
  const torch::Tensor out = model->forward_batch(one);
  ASSERT_EQ(out.sizes(), (std::vector<int64_t>{1, 80}));
  out.pow(2).mean().backward();
  EXPECT_TRUE(torch::isfinite(out).all().item<bool>());
  // One mesh: the T-Nets' FC BatchNorms normalise with their running statistics, unchanged;
  // the per-point BatchNorms use the batch's 80 points and update theirs.
  EXPECT_TRUE(torch::equal(buffers["feat.stn.bn4.running_mean"], fc_mean));
  EXPECT_FALSE(torch::equal(buffers["feat.stn.bn1.running_mean"], conv_mean));
  const torch::Tensor grad = model->named_parameters()["feat.stn.fc1.weight"].grad();
  ASSERT_TRUE(grad.defined());
  EXPECT_GT(grad.abs().sum().item<double>(), 0.0);
}

TEST(PointNet, BadBatchesAreRejectedWithTheReason) {
  nn::NetworkConfig config = pointnet_config();
  config.width = 0.25;
  const nn::SaliencyModel model = nn::make_model(config);
  TexturedMesh tri;
  tri.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  tri.faces = {0, 1, 2};
  const nn::ModelBatch one_face = nn::single_mesh_batch(inputs_of(tri), config, false);
  model->train();
  try {
    model->forward_batch(one_face);
    ADD_FAILURE() << "a training batch of one face was accepted";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("at least 2 points"), std::string::npos) << e.what();
  }
  model->eval();
  torch::NoGradGuard no_grad;
  EXPECT_EQ(model->forward_batch(one_face).sizes(), (std::vector<int64_t>{1, 1}));
  nn::ModelBatch wrong = one_face;
  wrong.net.segments = {2};
  try {
    model->forward_batch(wrong);
    ADD_FAILURE() << "segments that do not add up were accepted";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("add up to 2 faces"), std::string::npos) << e.what();
  }
}

TEST(PointNet, SpotMatchesTheReferenceCode) {
  // The reference's own forward (eval mode, channel=6, log_softmax left out) in float64 on the
  // Spot inputs of tests/data/reference/spot; texsal runs in float32.
  auto floats = [](const std::string& name) {
    const std::string npy = test::gunzip_to_temp(test::reference_file("inputs/" + name));
    const std::vector<double> d = read_npy(npy).as_double();
    return std::vector<float>(d.begin(), d.end());
  };
  NetworkInputs in;
  in.centers = floats("centers.npy.gz");
  in.normals = floats("normals.npy.gz");
  in.num_faces = static_cast<int64_t>(in.centers.size() / 3);
  in.corners.assign(9 * in.num_faces, 0.0f);
  in.neighbors.assign(3 * in.num_faces, 0);
  in.ring_1.assign(3 * in.num_faces, 0);
  in.ring_2.assign(6 * in.num_faces, 0);
  in.ring_3.assign(12 * in.num_faces, 0);
  ASSERT_EQ(in.num_faces, 5856);
  const std::string dir = test::corpus_dir() + "/models/pointnet/";
  const std::vector<float> expected = read_face_values(dir + "expected.csv", in.num_faces);

  const nn::NetworkConfig config = pointnet_config();
  const nn::SaliencyModel model = nn::make_model(config);
  load_exactly(*model, read_torch_state_dict(test::gunzip_to_temp(dir + "weights.pt.gz")));
  model->eval();
  torch::NoGradGuard no_grad;
  const torch::Tensor out = model->forward_batch(nn::single_mesh_batch(in, config, false));
  ASSERT_EQ(out.sizes(), (std::vector<int64_t>{1, in.num_faces}));
  const torch::Tensor want = torch::tensor(expected).unsqueeze(0);
  const double diff = max_abs_diff(out, want);
  std::printf("pointnet vs reference on Spot: max abs difference %.3g (expected std %.3g)\n", diff,
              want.std().item<double>());
  EXPECT_LT(diff, 1e-4);
}

}  // namespace
}  // namespace texsal
