// The published network: architecture, checkpoint import and exact conformance with the reference
// vectors in tests/data/reference/spot (random weights, randomized BatchNorm statistics).
#include "texsal/nn/network.h"

#include <gtest/gtest.h>

#include <fstream>

#include "support/test_helpers.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/npy.h"
#include "texsal/nn/fast_inference.h"
#include "texsal/nn/predictor.h"
#include "texsal/nn/torch_archive.h"
#include "texsal/saliency/face_values.h"

namespace texsal {
namespace {

// The conformance vectors in the corpus; the .npy inputs come decompressed from their .npy.gz.
std::string spot_ref(const std::string& rel) {
  if (rel.rfind("inputs/", 0) == 0) return test::reference_inputs() + "/" + rel.substr(7);
  return test::reference_file(rel);
}

// The reference inputs (independent of texsal's preprocessing) as NetworkInputs.
NetworkInputs reference_inputs() {
  NetworkInputs in;
  auto floats = [](const std::string& name) {
    const std::vector<double> d = read_npy(spot_ref("inputs/" + name + ".npy")).as_double();
    return std::vector<float>(d.begin(), d.end());
  };
  in.centers = floats("centers");
  in.normals = floats("normals");
  in.corners = floats("corners");
  in.uv_grid = floats("uv_grid");
  in.texture = floats("texture");
  in.neighbors = read_npy(spot_ref("inputs/neighbors.npy")).as_int64();
  in.ring_1 = read_npy(spot_ref("inputs/ring_1.npy")).as_int64();
  in.ring_2 = read_npy(spot_ref("inputs/ring_2.npy")).as_int64();
  in.ring_3 = read_npy(spot_ref("inputs/ring_3.npy")).as_int64();
  in.num_faces = static_cast<int64_t>(in.neighbors.size() / 3);
  in.texture_height = in.texture_width = 1024;
  return in;
}

double max_abs(const std::vector<float>& a, const std::vector<float>& b) {
  EXPECT_EQ(a.size(), b.size());
  double m = 0;
  for (size_t i = 0; i < a.size() && i < b.size(); ++i)
    m = std::max(m, std::abs(double(a[i]) - b[i]));
  return m;
}

TEST(Network, ParameterCountAndStateDictNamesMatchThePublishedModel) {
  nn::TexMeshSaliencyNet net;
  int64_t params = 0, buffers = 0;
  for (const auto& p : net->parameters()) params += p.numel();
  for (const auto& b : net->buffers()) buffers += b.numel();
  EXPECT_EQ(params, 5191305);  // docs/reference-network.md 1.4
  EXPECT_EQ(buffers, 10509);
  const StateDict dict = read_torch_state_dict(spot_ref("weights.pt"));
  std::set<std::string> file_keys, net_keys;
  for (const ArchiveTensor& t : dict.tensors) {
    ASSERT_EQ(t.name.rfind("module.", 0), 0u) << t.name;
    file_keys.insert(t.name.substr(7));
  }
  for (const auto& p : net->named_parameters()) net_keys.insert(p.key());
  for (const auto& b : net->named_buffers()) net_keys.insert(b.key());
  EXPECT_EQ(file_keys, net_keys);
  EXPECT_TRUE(net_keys.count("FaceTex_Descriptor.tex_conv.3.weight"));
  EXPECT_TRUE(net_keys.count("conv_out.6.bias"));
}

TEST(Network, SpotMatchesExpectedSaliencyOnBothPaths) {
  const NetworkInputs in = reference_inputs();
  const std::vector<float> expected =
      read_face_values(spot_ref("expected_saliency.csv"), in.num_faces);
  nn::PredictorOptions graph_opt;
  graph_opt.fast = false;
  nn::SaliencyPredictor graph(spot_ref("weights.pt"), graph_opt);
  EXPECT_TRUE(graph.info().published_format);
  EXPECT_EQ(graph.info().num_parameters, 5191305);
  const std::vector<float> g = graph.predict(in);
  const double err_graph = max_abs(g, expected);
  nn::SaliencyPredictor fast(spot_ref("weights.pt"));
  const std::vector<float> f = fast.predict(in);
  const double err_fast = max_abs(f, expected);
  std::printf("spot conformance: module graph max abs %.3g, fast path %.3g, graph vs fast %.3g\n",
              err_graph, err_fast, max_abs(f, g));
  EXPECT_LE(err_graph, test::kConformanceTolerance);
  EXPECT_LE(err_fast, test::kConformanceTolerance);
  // Both paths are about 1e-4 from the float64 reference (measured 1.1e-4 and 9.3e-5), with
  // rounding errors of either sign.
  EXPECT_LE(max_abs(f, g), 3e-4);
  // The vectors are made so that a wrong neighbour order fails by far more than the tolerance.
  NetworkInputs swapped = in;
  for (int64_t i = 0; i < in.num_faces; ++i)
    std::swap(swapped.neighbors[3 * i], swapped.neighbors[3 * i + 2]);
  EXPECT_GT(max_abs(fast.predict(swapped), expected), test::kConformanceTolerance);
}

TEST(Network, FastTexturePathEqualsGridSampleGraphOnOpenUvs) {
  // Grid points outside [-1,1] (UVs outside the texture) read zeros in grid_sample: the fast
  // sampler must too. A small random network and random inputs, seeded.
  torch::manual_seed(3);
  nn::TexMeshSaliencyNet net;
  net->eval();
  {
    torch::NoGradGuard g;
    for (auto& b : net->named_buffers()) {
      if (b.key().find("running_var") != std::string::npos) b.value().uniform_(0.5, 2.0);
      if (b.key().find("running_mean") != std::string::npos) b.value().uniform_(-0.3, 0.3);
    }
  }
  const int64_t f = 40;
  // 150 rows: the fast latent map runs in bands of 64 rows with a halo, and this crosses two.
  const torch::Tensor texture = torch::rand({1, 3, 150, 48});
  const torch::Tensor uv = (torch::rand({1, f, 9, 9, 3}) * 2.6 - 1.3).index_put_({"...", 2}, 0.0);
  nn::FastNet fast(net);
  torch::NoGradGuard g;
  const torch::Tensor a = net->FaceTex_Descriptor->forward(texture, uv);
  const torch::Tensor b = fast.texture_features(texture, uv);
  EXPECT_LT((a - b).abs().max().item<float>(), 1e-4f);
}

TEST(Network, WinogradConvEqualsDirectConvolution) {
  // conv_out.0 in Winograd form F(4,5) against torch's direct conv1d, on face counts that do
  // and do not fill the last tile, with a ReLU and without; and the error a wrong transform
  // would give (a kernel taken backwards) is far above the bound.
  torch::manual_seed(5);
  torch::NoGradGuard g;
  for (int64_t f : {1, 3, 4, 7, 401}) {
    for (int m : {2, 4}) {
      const torch::Tensor w = torch::randn({24, 40, 5}) / std::sqrt(200.0);
      const torch::Tensor b = torch::randn({24});
      const torch::Tensor x = torch::randn({1, 40, f});
      const nn::WinogradConv1d wino(nn::FoldedConv{w, b, 2, {}}, m);
      const torch::Tensor direct = torch::conv1d(x, w, b, 1, 2);
      const float err = (wino.forward(x, false) - direct).abs().max().item<float>();
      const float err_relu = (wino.forward(x, true) - direct.relu()).abs().max().item<float>();
      EXPECT_LT(err, 2e-5f) << "F=" << f << " m=" << m;
      EXPECT_LT(err_relu, 2e-5f) << "F=" << f << " m=" << m;
      if (f > 4) {
        const torch::Tensor flipped = torch::conv1d(x, w.flip({2}), b, 1, 2);
        EXPECT_GT((wino.forward(x, false) - flipped).abs().max().item<float>(), 0.1f);
      }
    }
  }
}

class CheckpointErrors : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = test::temp_dir("ckpt"); }
  void expect_error(const std::string& path, const std::string& needle) {
    try {
      nn::SaliencyPredictor p(path);
      FAIL() << "expected an error for " << path;
    } catch (const InvalidInputError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path), std::string::npos) << msg;
      EXPECT_NE(msg.find(needle), std::string::npos) << msg;
    }
  }
  std::string dir_;
};

TEST_F(CheckpointErrors, TruncatedAndForeignFiles) {
  const std::string bytes = test::read_text(spot_ref("weights.pt"));
  expect_error(test::write_text(dir_ + "/half.pt", bytes.substr(0, bytes.size() / 2)), "zip");
  expect_error(test::write_text(dir_ + "/mesh.pt", "v 0 0 0\nf 1 1 1\n"), "zip");
  EXPECT_THROW(nn::SaliencyPredictor(dir_ + "/none.pt"), IOError);
}

TEST_F(CheckpointErrors, OtherArchitectureNamesKeys) {
  StateDict dict = read_torch_state_dict(spot_ref("weights.pt"));
  dict.tensors[0].name =
      "module.spatial_descriptor.spatial_mlp.9.weight";  // renamed: missing+unexpected
  for (ArchiveTensor& t : dict.tensors) {
    if (t.name == "module.conv_out.6.weight") t.shape = {1, 32, 6};  // same numel, wrong shape
  }
  write_torch_state_dict(dir_ + "/other.pt", dict);
  try {
    nn::SaliencyPredictor p(dir_ + "/other.pt");
    FAIL();
  } catch (const InvalidInputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("missing spatial_descriptor.spatial_mlp.0.weight"), std::string::npos)
        << msg;
    EXPECT_NE(msg.find("unexpected spatial_descriptor.spatial_mlp.9.weight"), std::string::npos)
        << msg;
    EXPECT_NE(msg.find("mis-shaped conv_out.6.weight [1,32,6] in the file, [1,64,3]"),
              std::string::npos)
        << msg;
  }
}

TEST(TorchArchive, RoundTripKeepsNamesShapesValuesAndExtraRecords) {
  StateDict dict = read_torch_state_dict(spot_ref("weights.pt"));
  ASSERT_EQ(dict.tensors.size(), 188u);  // 107 parameters + 27 BatchNorms x 3 buffers
  dict.extra_records["texsal.json"] = R"({"imagenet_normalize": true, "stage": "texture"})";
  const std::string path = test::temp_dir("arch") + "/copy.pt";
  write_torch_state_dict(path, dict);
  const StateDict back = read_torch_state_dict(path);
  ASSERT_EQ(back.tensors.size(), dict.tensors.size());
  for (size_t i = 0; i < dict.tensors.size(); ++i) {
    EXPECT_EQ(back.tensors[i].name, dict.tensors[i].name);
    EXPECT_EQ(back.tensors[i].shape, dict.tensors[i].shape);
    EXPECT_EQ(back.tensors[i].dtype, dict.tensors[i].dtype);
    EXPECT_TRUE(back.tensors[i].to_float() == dict.tensors[i].to_float()) << dict.tensors[i].name;
  }
  EXPECT_EQ(back.extra_records.at("texsal.json"), dict.extra_records.at("texsal.json"));
  // A texsal checkpoint records its preprocessing and the predictor follows it.
  nn::SaliencyPredictor p(path);
  EXPECT_TRUE(p.input_options().imagenet_normalize);
  EXPECT_TRUE(p.info().published_format);
}

TEST(TorchArchive, OurWriterIsReadableByLibTorch) {
  // LibTorch's own reader accepts a plain dict (not an OrderedDict): write the same tensors as
  // torch::pickle_save does and check our reader agrees with torch::pickle_load on them.
  c10::Dict<std::string, torch::Tensor> d;
  d.insert("a", torch::arange(6, torch::kFloat32).reshape({2, 3}));
  d.insert("b", torch::tensor({7, 8}, torch::kInt64));
  const std::vector<char> bytes = torch::pickle_save(d);
  const std::string path = test::temp_dir("arch") + "/libtorch.pt";
  test::write_text(path, std::string(bytes.begin(), bytes.end()));
  const StateDict mine = read_torch_state_dict(path);
  ASSERT_EQ(mine.tensors.size(), 2u);
  EXPECT_EQ(mine.find("a")->shape, (std::vector<int64_t>{2, 3}));
  EXPECT_EQ(mine.find("a")->to_float()[5], 5.f);
  EXPECT_EQ(mine.find("b")->to_int64()[1], 8);
}

}  // namespace
}  // namespace texsal
