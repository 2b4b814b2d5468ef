// The mesh comparison models meshnet (iMoonLab/MeshNet) and meshnet++ (VimsLab/MeshNet2): parameter
// counts of the reference codes, packed batches against single meshes, the fused layers' gradients
// against finite differences, weight compatibility with the reference codes (tests/data/models/
// meshnet/ and meshnet/meshnet2/, written by tests/gen/gen_meshnet.py) and meshnet++'s
// preprocessing.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>

#include "model_test_util.h"
#include "support/test_helpers.h"
#include "texsal/mesh/error.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/mesh/npy.h"
#include "texsal/mesh/topology.h"
#include "texsal/nn/checkpoint.h"
#include "texsal/nn/model.h"
#include "texsal/nn/torch_archive.h"
#include "texsal/saliency/face_values.h"
#include "texsal/texture/network_inputs.h"

namespace texsal::nn {
namespace {

using test_util::batch_of;
using test_util::config_for;
using test_util::inputs_of;
using test_util::read_column;

const NetworkInputs& sphere_inputs() {
  static const NetworkInputs in = inputs_of(test::icosphere(2, 0.7));  // 320 faces, closed
  return in;
}
const NetworkInputs& strip_inputs() {
  static const NetworkInputs in = inputs_of(test::open_strip(30));  // 60 faces, open
  return in;
}

// Trainable parameters of the backbone (everything but "stage" and "head") and of the head.
std::map<std::string, int64_t> parameters_by_part(const torch::nn::Module& net) {
  std::map<std::string, int64_t> parts;
  for (const auto& p : net.named_parameters(true)) {
    if (!p.value().requires_grad()) continue;
    const std::string top = p.key().substr(0, p.key().find('.'));
    parts[top == "head" || top == "stage" ? top : "backbone"] += p.value().numel();
  }
  return parts;
}

// Every BatchNorm's running statistics from one train-mode pass over `batch` (momentum 1), then
// moved off them (mean + U(-0.2, 0.2) std, var x U(0.7, 1.4)): eval mode then normalises about as
// training would (activations of order 1 through every layer), without being the train-mode
// output. Seeded by the caller's torch::manual_seed.
void calibrate_running_stats(SaliencyModel& net, const ModelBatch& batch) {
  std::vector<std::pair<torch::Tensor, torch::Tensor>> stats;
  std::vector<torch::nn::BatchNormOptions*> options;
  for (const auto& m : net->modules()) {
    if (auto* bn = m->as<torch::nn::BatchNorm1d>()) {
      options.push_back(&bn->options);
      stats.emplace_back(bn->running_mean, bn->running_var);
    } else if (auto* bn2 = m->as<torch::nn::BatchNorm2d>()) {
      options.push_back(&bn2->options);
      stats.emplace_back(bn2->running_mean, bn2->running_var);
    }
  }
  ASSERT_FALSE(stats.empty());
  torch::NoGradGuard no_grad;
  for (auto* o : options) o->momentum(1.0);
  net->train();
  net->forward_batch(batch);
  for (auto* o : options) o->momentum(0.1);
  for (auto& [mean, var] : stats) {
    mean.add_(var.sqrt() * torch::empty_like(mean).uniform_(-0.2, 0.2));
    var.mul_(torch::empty_like(var).uniform_(0.7, 1.4));
  }
}

// The batch in float64 (geometry stage), for a model converted with ->to(torch::kFloat64).
ModelBatch in_float64(ModelBatch b) {
  b.net.centers = b.net.centers.to(torch::kFloat64);
  b.net.normals = b.net.normals.to(torch::kFloat64);
  b.net.corners = b.net.corners.to(torch::kFloat64);
  return b;
}

void expect_packed_equals_separate(const std::string& model) {
  torch::manual_seed(3);
  const NetworkConfig config = config_for(model, "geometry", 0.25);
  SaliencyModel net = make_model(config);
  const ModelBatch a = batch_of(sphere_inputs(), config);
  const ModelBatch b = batch_of(strip_inputs(), config);
  const ModelBatch ab = test_util::packed_batch_of(sphere_inputs(), strip_inputs(), config);
  calibrate_running_stats(net, ab);
  const int64_t fa = sphere_inputs().num_faces, fb = strip_inputs().num_faces;

  net->train();
  const torch::Tensor trained = net->forward_batch(ab);
  ASSERT_EQ(trained.sizes(), (std::vector<int64_t>{1, fa + fb}));
  EXPECT_TRUE(torch::isfinite(trained).all().item<bool>());

  net->eval();
  torch::NoGradGuard no_grad;
  const torch::Tensor both = net->forward_batch(ab);
  const torch::Tensor one = net->forward_batch(a), two = net->forward_batch(b);
  ASSERT_EQ(one.sizes(), (std::vector<int64_t>{1, fa}));
  ASSERT_EQ(two.sizes(), (std::vector<int64_t>{1, fb}));
  EXPECT_TRUE(torch::isfinite(both).all().item<bool>());
  const double d1 = (both.narrow(1, 0, fa) - one).abs().max().item<double>();
  const double d2 = (both.narrow(1, fa, fb) - two).abs().max().item<double>();
  std::printf("%s packed vs separate, eval: max abs %.3g, %.3g; output std %.3g\n", model.c_str(),
              d1, d2, both.std().item<double>());
  EXPECT_LT(d1, 1e-5);
  EXPECT_LT(d2, 1e-5);
  EXPECT_GT(both.std().item<double>(), 1e-2);  // not a constant
}

// The gradient of a fixed random projection of the eval-mode output (float64) with respect to a
// few entries of `param`, against central differences of step `eps`.
void expect_gradient_matches_differences(const std::string& model, const std::string& param,
                                         double eps = 1e-6) {
  torch::manual_seed(4);
  const NetworkConfig config = config_for(model, "geometry", 0.25);
  SaliencyModel net = make_model(config);
  net->to(torch::kFloat64);
  const ModelBatch batch = in_float64(batch_of(sphere_inputs(), config));
  calibrate_running_stats(net, batch);
  net->eval();
  torch::Tensor p;
  for (auto& q : net->named_parameters(true))
    if (q.key() == param) p = q.value();
  ASSERT_TRUE(p.defined()) << param;
  const torch::Tensor proj =
      torch::randn({1, sphere_inputs().num_faces}, torch::TensorOptions(torch::kFloat64));
  auto loss = [&]() { return (net->forward_batch(batch) * proj).sum(); };
  net->zero_grad();
  loss().backward();
  const torch::Tensor grad = p.grad().clone().reshape({-1});
  const int64_t count = p.numel();
  double worst = 0, scale = 0;
  for (int64_t i : {int64_t{0}, count / 3, count / 2, count - 1}) {
    torch::NoGradGuard no_grad;

    torch::Tensor flat = p.view({-1});
    const double v = flat[i].item<double>();
    flat[i] = v + eps;
    const double up = loss().item<double>();
    flat[i] = v - eps;
    const double down = loss().item<double>();
    flat[i] = v;
    const double numeric = (up - down) / (2 * eps), analytic = grad[i].item<double>();
    worst = std::max(worst, std::abs(numeric - analytic));
    scale = std::max(scale, std::abs(numeric));
  }
  std::printf("%s d/d %s: max |analytic - numeric| %.3g (largest |gradient| %.3g)\n", model.c_str(),
              param.c_str(), worst, scale);
  EXPECT_GT(scale, 1e-6);
  EXPECT_LT(worst, 1e-6 * std::max(1.0, scale));
}

// Every parameter's gradient of a random projection of the eval-mode output in float32 (the
// oneDNN convolutions with their own backward) against float64 (LibTorch's convolutions), same
// weights: the largest difference per tensor, relative to the tensor's largest float64 gradient.
void expect_float32_gradients_match_float64(const std::string& model) {
  const NetworkConfig config = config_for(model, "geometry", 0.25);
  const ModelBatch batch = batch_of(sphere_inputs(), config);
  torch::manual_seed(6);
  SaliencyModel net = make_model(config);
  calibrate_running_stats(net, batch);
  net->eval();
  const torch::Tensor proj = torch::randn({1, sphere_inputs().num_faces});
  std::map<std::string, torch::Tensor> grads[2];
  for (int pass = 0; pass < 2; ++pass) {
    if (pass == 1) net->to(torch::kFloat64);
    const ModelBatch b = pass == 1 ? in_float64(batch) : batch;
    net->zero_grad();
    (net->forward_batch(b) * proj.to(b.net.centers.dtype())).sum().backward();
    for (const auto& p : net->named_parameters(true))
      grads[pass][p.key()] = p.value().grad().to(torch::kFloat64).clone();
  }
  double worst = 0;
  std::string worst_name;
  for (const auto& [name, g64] : grads[1]) {
    const double scale = g64.abs().max().item<double>();
    ASSERT_GT(scale, 0) << name;
    const double d = (grads[0].at(name) - g64).abs().max().item<double>() / scale;
    if (d > worst) worst = d, worst_name = name;
  }
  std::printf(
      "%s float32 vs float64 gradients of %zu tensors: largest relative difference %.3g "
      "(%s)\n",
      model.c_str(), grads[1].size(), worst, worst_name.c_str());
  EXPECT_LT(worst, 1e-4);
}

// ---- meshnet --------------------------------------------------------------------------------

TEST(MeshNetModel, ParameterCountsAndNamesAreTheReferences) {
  SaliencyModel net = make_model(config_for("meshnet"));
  const std::map<std::string, int64_t> parts = parameters_by_part(*net);
  const int64_t total = count_trainable_parameters(*net);
  std::printf("meshnet trainable parameters: backbone %lld, head %lld, total %lld\n",
              static_cast<long long>(parts.at("backbone")),
              static_cast<long long>(parts.at("head")), static_cast<long long>(total));
  EXPECT_EQ(parts.at("backbone"), 3585919);  // iMoonLab/MeshNet without its classifier
  EXPECT_EQ(parts.at("head"), 279553);
  EXPECT_EQ(parts.count("stage"), 0u);
  EXPECT_EQ(total, 3865472);

  std::map<std::string, std::vector<int64_t>> shapes;
  for (const auto& p : net->named_parameters(true))
    shapes[p.key()] = std::vector<int64_t>(p.value().sizes().begin(), p.value().sizes().end());
  using Shape = std::vector<int64_t>;
  EXPECT_EQ(shapes["structural_descriptor.FKC.weight_alpha"], (Shape{1, 64, 4}));
  EXPECT_EQ(shapes["structural_descriptor.FRC.rotate_mlp.3.weight"], (Shape{32, 32, 1}));
  EXPECT_EQ(shapes["structural_descriptor.structural_mlp.0.weight"], (Shape{131, 131, 1}));
  EXPECT_EQ(shapes["mesh_conv1.concat_mlp.0.weight"], (Shape{131, 262, 1, 1}));
  EXPECT_EQ(shapes["mesh_conv2.concat_mlp.0.weight"], (Shape{256, 512, 1, 1}));
  EXPECT_EQ(shapes["concat_mlp.0.weight"], (Shape{1024, 1792, 1}));
  EXPECT_EQ(shapes["head.6.weight"], (Shape{1, 64, 1}));

  // The colour stage adds its encoder and 64 inputs to the head's first layer, nothing else.
  SaliencyModel color = make_model(config_for("meshnet", "color"));
  const std::map<std::string, int64_t> cparts = parameters_by_part(*color);
  EXPECT_EQ(cparts.at("backbone"), parts.at("backbone"));
  EXPECT_EQ(cparts.at("head"), parts.at("head") + 64 * 256);
  EXPECT_GT(cparts.at("stage"), 0);
}

TEST(MeshNetModel, PackedBatchEqualsMeshesRunAlone) {
  expect_packed_equals_separate("meshnet");
}

TEST(MeshNetModel, Float32GradientsMatchFloat64) {
  expect_float32_gradients_match_float64("meshnet");
}

TEST(MeshNetModel, KernelCorrelationGradientMatchesDifferences) {
  expect_gradient_matches_differences("meshnet", "structural_descriptor.FKC.weight_alpha");
  expect_gradient_matches_differences("meshnet", "structural_descriptor.FKC.weight_beta");
  expect_gradient_matches_differences("meshnet", "mesh_conv1.concat_mlp.0.weight");
}

TEST(MeshNetModel, FaceIdsOutsideTheBatchAreAnError) {
  const NetworkConfig config = config_for("meshnet", "geometry", 0.25);
  SaliencyModel net = make_model(config);
  ModelBatch b = batch_of(sphere_inputs(), config);
  b.net.neighbors = b.net.neighbors.clone();
  b.net.neighbors[0][5][1] = sphere_inputs().num_faces;  // one past the last face
  try {
    net->forward_batch(b);
    FAIL() << "an out-of-range neighbour was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("neighbors holds a face id outside 0..319"),
              std::string::npos)
        << e.what();
  }
}

// The published preprocessing's inputs of Spot (tests/data/reference/spot/inputs, closed,
// 5,856 faces), which texsal's preprocessing reproduces and gen_meshnet.py feeds the reference.
NetworkInputs spot_reference_inputs() {
  const std::string dir = test::reference_inputs();
  NetworkInputs in;
  auto floats = [&](const std::string& name) {
    const std::vector<double> d = read_npy(dir + "/" + name + ".npy").as_double();
    return std::vector<float>(d.begin(), d.end());
  };
  in.centers = floats("centers");
  in.normals = floats("normals");
  in.corners = floats("corners");
  in.neighbors = read_npy(dir + "/neighbors.npy").as_int64();
  in.ring_1 = read_npy(dir + "/ring_1.npy").as_int64();
  in.ring_2 = read_npy(dir + "/ring_2.npy").as_int64();
  in.ring_3 = read_npy(dir + "/ring_3.npy").as_int64();
  in.num_faces = static_cast<int64_t>(in.neighbors.size() / 3);
  return in;
}

// The reference code's state_dict (tests/data/models/<folder>/) on Spot's published inputs gives
// the reference's outputs within 1e-4.
void expect_reference_outputs(const std::string& model, const std::string& folder) {
  const std::string dir = test::corpus_dir() + "/models/" + folder;
  const std::string weights = test::gunzip_to_temp(dir + "/weights.pt.gz");
  ASSERT_FALSE(weights.empty());
  const NetworkInputs in = spot_reference_inputs();
  ASSERT_EQ(in.num_faces, 5856);
  const std::vector<float> expected = read_face_values(dir + "/expected.csv", in.num_faces);

  const NetworkConfig config = config_for(model);
  SaliencyModel net = make_model(config);
  load_state_dict(*net, read_torch_state_dict(weights), weights, config.describe());
  net->eval();
  torch::NoGradGuard no_grad;
  const torch::Tensor out = net->forward_batch(batch_of(in, config));
  ASSERT_EQ(out.sizes(), (std::vector<int64_t>{1, in.num_faces}));
  const torch::Tensor ref = torch::tensor(expected).unsqueeze(0);
  const double diff = (out - ref).abs().max().item<double>();
  std::printf("%s vs the reference on Spot (%lld faces): max abs %.3g (output std %.3g)\n",
              model.c_str(), static_cast<long long>(in.num_faces), diff, ref.std().item<double>());
  EXPECT_LT(diff, 1e-4);
  EXPECT_GT(ref.std().item<double>(), 0.1);
}

TEST(MeshNetModel, ReferenceWeightsGiveTheReferenceOutputs) {
  expect_reference_outputs("meshnet", "meshnet");
}

// ---- meshnet++ ------------------------------------------------------------------------------

TEST(MeshNet2Model, ParameterCountsAndNamesAreTheReferences) {
  SaliencyModel net = make_model(config_for("meshnet++"));
  const std::map<std::string, int64_t> parts = parameters_by_part(*net);
  const int64_t total = count_trainable_parameters(*net);
  std::printf("meshnet++ trainable parameters: backbone %lld, head %lld, total %lld\n",
              static_cast<long long>(parts.at("backbone")),
              static_cast<long long>(parts.at("head")), static_cast<long long>(total));
  EXPECT_EQ(parts.at("backbone"), 999296);  // VimsLab/MeshNet2 without its classifier
  EXPECT_EQ(parts.at("head"), 279553);
  EXPECT_EQ(total, 1278849);
  // No frozen tensors: the reference's barycentric sample weights are preprocessing here.
  int64_t all = 0;
  for (const auto& p : net->parameters(true)) all += p.numel();
  EXPECT_EQ(all, total);

  std::map<std::string, std::vector<int64_t>> shapes;
  for (const auto& p : net->named_parameters(true))
    shapes[p.key()] = std::vector<int64_t>(p.value().sizes().begin(), p.value().sizes().end());
  using Shape = std::vector<int64_t>;
  EXPECT_EQ(shapes["point_descriptor.spatial_mlp.0.weight"], (Shape{64, 3, 1}));
  EXPECT_EQ(shapes["normal_descriptor.spatial_mlp.1.weight"], (Shape{64}));
  EXPECT_EQ(shapes["conv_surface_3.directions"], (Shape{3, 64}));
  EXPECT_EQ(shapes["mesh_block_1.meshblock1.conv_face_1.concat_mlp.0.weight"],
            (Shape{128, 320, 1}));
  EXPECT_EQ(shapes["mesh_block_1.meshblock3.conv_face_2.concat_mlp.0.weight"], (Shape{64, 128, 1}));
  EXPECT_EQ(shapes["mesh_block_2.denselayer1.pconv_face_1.concat_mlp.0.weight"],
            (Shape{128, 512, 1}));
  EXPECT_EQ(shapes["mesh_block_3.denselayer4.pconv_face_1.concat_mlp.0.weight"],
            (Shape{128, 960, 1}));
  EXPECT_EQ(shapes["head.0.weight"], (Shape{256, 1024, 1}));
}

// The reference forward (VimsLab/MeshNet2, pool_rate 1) run by gen_meshnet.py on the samples
// texsal's preprocessing draws (the script draws them the same way and hands them to the
// reference's ConvSurface), so this checks every layer but the sampling itself.
TEST(MeshNet2Model, ReferenceWeightsGiveTheReferenceOutputsOnTheSameSamples) {
  expect_reference_outputs("meshnet++", "meshnet/meshnet2");
}

TEST(MeshNet2Model, PackedBatchEqualsMeshesRunAlone) {
  expect_packed_equals_separate("meshnet++");
}

TEST(MeshNet2Model, Float32GradientsMatchFloat64) {
  expect_float32_gradients_match_float64("meshnet++");
}

TEST(MeshNet2Model, SurfaceConvolutionGradientMatchesDifferences) {
  // A direction's maximum over the samples has a kink wherever the best sample changes; of the
  // 320 maxima an entry moves, some switch within a step of 1e-7 (differences off by 1 %), none
  // within 1e-8 (off by 1e-8 relative, float64 rounding).
  expect_gradient_matches_differences("meshnet++", "conv_surface_1.directions", 1e-8);
  expect_gradient_matches_differences("meshnet++", "conv_surface_3.directions", 1e-8);
  expect_gradient_matches_differences("meshnet++",
                                      "mesh_block_1.meshblock1.conv_face_1.concat_mlp.0.weight");
}

TEST(MeshNet2Model, SamplesAreFixedPerMeshAndFollowRotations) {
  torch::manual_seed(5);
  const NetworkConfig config = config_for("meshnet++", "geometry", 0.25);
  SaliencyModel net = make_model(config);
  net->to(torch::kFloat64);
  const NetworkInputs& in = sphere_inputs();
  calibrate_running_stats(net, in_float64(batch_of(in, config)));
  net->eval();
  torch::NoGradGuard no_grad;
  // Two preparations of the same mesh give the same samples, hence the same output.
  const torch::Tensor a = net->forward_batch(in_float64(batch_of(in, config)));
  const torch::Tensor b = net->forward_batch(in_float64(batch_of(in, config)));
  EXPECT_TRUE(torch::equal(a, b));
  // The samples are barycentric, so rotating the inputs after preprocessing (as training does)
  // rotates the sample points with them: the mesh rotated by R, run with every learned direction
  // on xyz rotated by R too (ConvSurface's directions, the point and normal descriptors' first
  // convolutions), gives the unrotated output.
  ModelBatch rotated = in_float64(batch_of(in, config));
  const double c30 = std::cos(M_PI / 6), s30 = std::sin(M_PI / 6);
  const torch::Tensor r =  // Rx(30 degrees) Rz(30 degrees)
      torch::matmul(torch::tensor({1.0, 0.0, 0.0, 0.0, c30, -s30, 0.0, s30, c30}, torch::kFloat64)
                        .view({3, 3}),
                    torch::tensor({c30, -s30, 0.0, s30, c30, 0.0, 0.0, 0.0, 1.0}, torch::kFloat64)
                        .view({3, 3}));
  auto rotate = [&](const torch::Tensor& x) {  // [1,3k,N]
    const int64_t k = x.size(1) / 3, n = x.size(2);
    return torch::matmul(r, x.view({k, 3, n})).view({1, 3 * k, n});
  };
  rotated.net.centers = rotate(rotated.net.centers);
  rotated.net.corners = rotate(rotated.net.corners);
  rotated.net.normals = rotate(rotated.net.normals);
  for (auto& p : net->named_parameters(true)) {
    const std::string& k = p.key();
    if (k.find("conv_surface_") == 0 && k.find(".directions") != std::string::npos)
      p.value().copy_(torch::matmul(r, p.value()));
    if (k == "point_descriptor.spatial_mlp.0.weight" ||
        k == "normal_descriptor.spatial_mlp.0.weight")
      p.value().copy_(torch::matmul(p.value().squeeze(-1), r.t()).unsqueeze(-1));
  }
  const torch::Tensor c = net->forward_batch(rotated);
  const double diff = (c - a).abs().max().item<double>();
  std::printf("meshnet++ rotated mesh and rotated kernels vs the original: max abs %.3g\n", diff);
  EXPECT_LT(diff, 1e-9 * std::max(1.0, a.abs().max().item<double>()));
  EXPECT_GT(a.std().item<double>(), 1e-2);
}

// The samples follow one ring order whatever order the inputs list the rings in: Spot's published
// inputs with every ring row shuffled give the same output (float64, so only summation order
// differs), and texsal's own preprocessing (walk order) the published inputs' output.
TEST(MeshNet2Model, SamplesDoNotDependOnTheOrderOfRingRows) {
  torch::manual_seed(8);
  const NetworkConfig config = config_for("meshnet++", "geometry", 0.25);
  SaliencyModel net = make_model(config);
  net->to(torch::kFloat64);
  const NetworkInputs published = spot_reference_inputs();
  calibrate_running_stats(net, in_float64(batch_of(published, config)));
  net->eval();
  torch::NoGradGuard no_grad;
  const torch::Tensor a = net->forward_batch(in_float64(batch_of(published, config)));

  NetworkInputs shuffled = published;
  std::mt19937 rng(3);
  for (auto* ring : {&shuffled.ring_1, &shuffled.ring_2, &shuffled.ring_3}) {
    const size_t w = ring->size() / static_cast<size_t>(shuffled.num_faces);
    for (size_t f = 0; f < static_cast<size_t>(shuffled.num_faces); ++f)
      std::shuffle(ring->begin() + f * w, ring->begin() + (f + 1) * w, rng);
  }
  const torch::Tensor b = net->forward_batch(in_float64(batch_of(shuffled, config)));
  const double scale = std::max(1.0, a.abs().max().item<double>());
  const double d_shuffled = (b - a).abs().max().item<double>();

  const TexturedMesh spot = load_mesh(test::corpus_mesh("keenan-crane/spot/spot_textured.obj"));
  NetworkInputs own = inputs_of(spot);
  ASSERT_EQ(own.num_faces, published.num_faces);
  ASSERT_NE(own.ring_2, published.ring_2);  // texsal lists the rings in another order
  own.centers = published.centers;          // the same geometry to float rounding; compare rings
  own.normals = published.normals;
  own.corners = published.corners;
  const torch::Tensor c = net->forward_batch(in_float64(batch_of(own, config)));
  const double d_own = (c - a).abs().max().item<double>();
  std::printf(
      "meshnet++ on Spot, ring rows shuffled: max abs %.3g; texsal's ring order: %.3g "
      "(outputs up to %.3g)\n",
      d_shuffled, d_own, scale);
  EXPECT_LT(d_shuffled, 1e-9 * scale);
  EXPECT_LT(d_own, 1e-9 * scale);
  EXPECT_GT(a.std().item<double>(), 1e-2);
}

TEST(MeshNet2Model, IsolatedFaceIsRejectedByName) {
  TexturedMesh m = test::icosphere(1);  // 80 faces
  const int32_t v = m.num_vertices();
  m.positions.insert(m.positions.end(), {3, 0, 0, 4, 0, 0, 3, 1, 0});
  m.faces.insert(m.faces.end(), {v, v + 1, v + 2});
  m.face_materials.push_back(kNone);
  const NetworkInputs in = inputs_of(m);
  const NetworkConfig config = config_for("meshnet++");
  try {
    prepare_model_inputs(in, config);
    FAIL() << "an isolated face was accepted";
  } catch (const InvalidInputError& e) {
    const std::string msg = e.what();
    std::printf("%s\n", msg.c_str());
    EXPECT_NE(msg.find("face 80"), std::string::npos) << msg;
    EXPECT_NE(msg.find("isolated"), std::string::npos) << msg;
    EXPECT_NE(msg.find("ring_1"), std::string::npos) << msg;
  }
  // Without it the mesh is accepted, and meshnet (no preprocessing) takes either.
  EXPECT_NE(prepare_model_inputs(sphere_inputs(), config), nullptr);
  EXPECT_EQ(prepare_model_inputs(in, config_for("meshnet")), nullptr);
}

TEST(MeshNet2Model, FaceIdsOutsideTheBatchAreAnError) {
  const NetworkConfig config = config_for("meshnet++", "geometry", 0.25);
  SaliencyModel net = make_model(config);
  ModelBatch b = batch_of(sphere_inputs(), config);
  b.net.ring_3 = b.net.ring_3.clone();
  b.net.ring_3[0][7][11] = -1;
  EXPECT_THROW(net->forward_batch(b), Error);
}

TEST(MeshNet2Model, ForwardWithoutPreprocessingSaysSo) {
  const NetworkConfig config = config_for("meshnet++", "geometry", 0.25);
  SaliencyModel net = make_model(config);
  const ModelBatch b = single_mesh_batch(sphere_inputs(), config, false);  // no prep
  EXPECT_THROW(net->forward_batch(b), Error);
}

}  // namespace
}  // namespace texsal::nn
