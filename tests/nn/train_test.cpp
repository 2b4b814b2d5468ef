// `texsal train` on small generated datasets (CPU, tiny configuration): the loss decreases, the
// trained model beats a constant prediction on held-out meshes, resume after a kill matches an
// uninterrupted run (the kill at an exact epoch), checkpoints round-trip through the published
// format, ablations build, bad input stops the run before training. Plus the packed batch (meshes
// of different face counts) against the published stacked batch, and the learning-rate schedules.
#include <gtest/gtest.h>
#include <signal.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "support/blob_dataset.h"
#include "support/lat_long_sphere.h"
#include "support/test_helpers.h"
#include "texsal/mesh/image.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/nn/checkpoint.h"
#include "texsal/nn/network.h"
#include "texsal/nn/trainer.h"
#include "texsal/saliency/face_values.h"

namespace fs = std::filesystem;

namespace texsal {
namespace {

// A dataset ROOT/MeshFile/C/<name>/<name>.obj + SaliencyMap/C/<name>.csv of `n` wavy spheres of
// different face counts, each with its own texture of red blobs; the saliency of a face is the
// redness of the texture at its UV centroid, so it can be learnt from the texture alone and is
// rotation invariant.
std::string make_dataset(const std::string& root, int n, unsigned seed = 1) {
  std::mt19937 rng(seed);
  for (int i = 0; i < n; ++i) {
    TexturedMesh m = test::lat_long_sphere(14 + 2 * (i % 4), 9 + (i % 3), 32);
    const std::vector<float> red = test::paint_red_blobs(&m, rng);
    std::vector<float> target(m.num_faces());
    for (int f = 0; f < m.num_faces(); ++f)
      target[f] = 0.05f + 0.9f * test::at_uv_centroid(m, f, red);
    test::write_dataset_item(root, "mesh" + std::to_string(i), m, target);
  }
  return root;
}

const char* kTiny =
    "--width 0.125 --texture-size 32 --batch 2 --lr 0.01 --validation-fraction 0.15 "
    "--threads 1 -q";

TEST(Train, LossDecreasesAndBeatsConstantOnHeldOutMeshes) {
  const std::string dir = test::temp_dir("train_basic");
  const std::string root = make_dataset(dir + "/ds", 10);
  const test::RunResult r = test::run_texsal("train --dataset '" + root + "' -o '" + dir +
                                             "/run' --epochs 12 --seed 3 --depth 1 " + kTiny);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto log = test::read_jsonl(dir + "/run/metrics.jsonl");
  ASSERT_EQ(log.size(), 12u);
  const double first = log.front()["train_loss"], last = log.back()["train_loss"];
  std::printf("train loss %.4f -> %.4f\n", first, last);
  EXPECT_LT(last, 0.7 * first);
  const nlohmann::json res = nlohmann::json::parse(test::read_text(dir + "/run/results.json"));
  EXPECT_EQ(res["test_meshes"].get<int>(), 2);
  EXPECT_EQ(res["validation_meshes"].get<int>(), 1);
  const double cc = res["test"]["mean"]["cc"]["value"];
  std::printf("held-out test CC %.3f (a constant prediction: 0)\n", cc);
  EXPECT_GT(cc, 0.4);
  // The results table and the per-mesh predictions of the test split.
  EXPECT_NE(test::read_text(dir + "/run/results.md").find("| CC"), std::string::npos);
  EXPECT_TRUE(test::file_exists(dir + "/run/test_predictions/mesh8.csv"));
  EXPECT_TRUE(test::file_exists(dir + "/run/curves.png"));
  // Ground truth over prediction for both test meshes: 2 views of 240 px, 2 x 2 rows.
  const Image fig = load_image(dir + "/run/test_figure.png");
  EXPECT_EQ(fig.width, 2 * 240);
  EXPECT_EQ(fig.height, 2 * 2 * (18 + 240 + 28));
  // A second run reuses the preprocessing cache.
  const test::RunResult again =
      test::run_texsal("train --dataset '" + root + "' -o '" + dir + "/run2' --cache '" + dir +
                       "/run/cache' --epochs 1 --seed 3 --width 0.125 --depth 1 --texture-size 32 "
                       "--threads 1");
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_NE(again.err.find("(cached)"), std::string::npos) << again.err;

  // The checkpoint is in the published format and predicts what the trainer evaluated.
  const StateDict dict = read_torch_state_dict(dir + "/run/best.pt");
  for (const ArchiveTensor& t : dict.tensors) EXPECT_EQ(t.name.rfind("module.", 0), 0u) << t.name;
  ASSERT_TRUE(dict.extra_records.count("texsal.json"));
  const test::RunResult p =
      test::run_texsal("predict '" + root + "/MeshFile/C/mesh8/mesh8.obj' --weights '" + dir +
                       "/run/best.pt' -o '" + dir + "/p8.csv'");
  ASSERT_EQ(p.exit_code, 0) << p.err;
  const std::vector<float> a = read_face_values(dir + "/p8.csv");
  const std::vector<float> b = read_face_values(dir + "/run/test_predictions/mesh8.csv");
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) ASSERT_NEAR(a[i], b[i], 2e-6) << i;
}

TEST(Train, ResumeAfterKillMatchesUninterruptedRun) {
  const std::string dir = test::temp_dir("train_resume");
  const std::string root = make_dataset(dir + "/ds", 6);
  const std::string common = "train --dataset '" + root + "' --epochs 8 --seed 5 --depth 1 " +
                             std::string(kTiny) + " --cache '" + dir + "/cache' ";
  const test::RunResult full = test::run_texsal(common + "-o '" + dir + "/full'");
  ASSERT_EQ(full.exit_code, 0) << full.err;

  // The same run, ended the way a kill ends it (SIGKILL on itself) once epoch 3 is saved, then
  // resumed: the hidden --stop-after-epoch makes the point of the kill exact.
  const std::string run = dir + "/killed";
  const test::RunResult killed = test::run_texsal(common + "-o '" + run + "' --stop-after-epoch 3");
  EXPECT_EQ(killed.exit_code, 128 + SIGKILL) << killed.err;
  ASSERT_EQ(test::read_jsonl(run + "/metrics.jsonl").size(), 3u);
  const nlohmann::json state = nlohmann::json::parse(test::read_text(run + "/state/trainer.json"));
  EXPECT_EQ(state["epoch"].get<int>(), 3);
  EXPECT_TRUE(test::file_exists(run + "/state/epoch_3/optimizer.pt"));
  EXPECT_FALSE(test::file_exists(run + "/results.json")) << "the killed run finished";
  const test::RunResult resumed = test::run_texsal(common + "-o '" + run + "' --resume");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_NE(resumed.out.find("epochs 4-8"), std::string::npos) << resumed.out;

  const auto a = test::read_jsonl(dir + "/full/metrics.jsonl"),
             b = test::read_jsonl(run + "/metrics.jsonl");
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i]["train_loss"].get<double>(), b[i]["train_loss"].get<double>()) << i;
    EXPECT_EQ(a[i]["val_se"].get<double>(), b[i]["val_se"].get<double>()) << i;
  }
  const StateDict x = read_torch_state_dict(dir + "/full/last.pt");
  const StateDict y = read_torch_state_dict(run + "/last.pt");
  ASSERT_EQ(x.tensors.size(), y.tensors.size());
  for (size_t i = 0; i < x.tensors.size(); ++i) {
    EXPECT_EQ(x.tensors[i].to_float(), y.tensors[i].to_float()) << x.tensors[i].name;
  }
  // Resuming a finished run trains nothing more; other options are refused.
  const test::RunResult other =
      test::run_texsal("train --dataset '" + root + "' --epochs 8 --seed 6 --depth 1 " +
                       std::string(kTiny) + " -o '" + run + "' --resume");
  EXPECT_EQ(other.exit_code, 1);
  EXPECT_NE(other.err.find("other options"), std::string::npos) << other.err;
  const test::RunResult fresh = test::run_texsal(common + "-o '" + run + "'");
  EXPECT_EQ(fresh.exit_code, 1);
  EXPECT_NE(fresh.err.find("--resume"), std::string::npos) << fresh.err;
}

TEST(Train, StagesAndAblationsTrainAndPredict) {
  const std::string dir = test::temp_dir("train_ablations");
  const std::string root = make_dataset(dir + "/ds", 4);
  const std::vector<std::pair<std::string, std::string>> variants = {
      {"--stage geometry", "FaceTex_Descriptor"},
      {"--stage color", "FaceTex_Descriptor"},
      {"--without spatial", "spatial_descriptor"},
      {"--without shape", "FPR."},
      {"--without structural", "curve_descriptor"},
      {"--without aggregation", ""},
      {"--without latent-code", "texture_conv"},
      {"--without grid-expand", ""},
      {"--nearest", ""},
      {"--depth 3", "mesh_conv4"}};
  int k = 0;
  for (const auto& [flags, absent] : variants) {
    const std::string run = dir + "/run" + std::to_string(k++);
    const test::RunResult r = test::run_texsal(
        "train --dataset '" + root + "' -o '" + run + "' --epochs 1 " + kTiny + " --cache '" + dir +
        "/cache' " + (flags.find("--depth") == std::string::npos ? "--depth 1 " : "") + flags);
    ASSERT_EQ(r.exit_code, 0) << flags << ": " << r.err;
    const StateDict d = read_torch_state_dict(run + "/best.pt");
    for (const ArchiveTensor& t : d.tensors) {
      if (!absent.empty()) {
        EXPECT_EQ(t.name.find(absent), std::string::npos) << flags;
      }
    }
    const test::RunResult p =
        test::run_texsal("predict '" + root + "/MeshFile/C/mesh3/mesh3.obj' --weights '" + run +
                         "/best.pt' -o '" + run + "/p.csv'");
    ASSERT_EQ(p.exit_code, 0) << flags << ": " << p.err;
    const std::vector<float> a = read_face_values(run + "/p.csv");
    const std::vector<float> b = read_face_values(run + "/test_predictions/mesh3.csv");
    ASSERT_EQ(a.size(), b.size()) << flags;
    for (size_t i = 0; i < a.size(); ++i) ASSERT_NEAR(a[i], b[i], 2e-6) << flags << " " << i;
    if (flags == "--stage geometry" || flags == "--stage color") {
      // A mesh without UVs or texture: the geometry stage predicts it, the others refuse it.
      save_mesh(test::icosphere(2), run + "/plain.obj");
      const test::RunResult g = test::run_texsal("predict '" + run + "/plain.obj' --weights '" +
                                                 run + "/best.pt' -o '" + run + "/plain.csv'");
      if (flags == "--stage geometry") {
        ASSERT_EQ(g.exit_code, 0) << g.err;
        EXPECT_EQ(read_face_values(run + "/plain.csv").size(), 320u);
      } else {
        EXPECT_EQ(g.exit_code, 1);
        EXPECT_NE(g.err.find("geometry-stage checkpoint"), std::string::npos) << g.err;
      }
    }
  }
}

TEST(Train, BadInputStopsBeforeTrainingOrIsSkipped) {
  const std::string dir = test::temp_dir("train_bad");
  const std::string root = make_dataset(dir + "/ds", 5);
  const std::string base =
      "train --dataset '" + root + "' --epochs 1 --depth 1 " + std::string(kTiny);
  // Missing CSV.
  fs::rename(root + "/SaliencyMap/C/mesh1.csv", dir + "/mesh1.csv");
  test::RunResult r = test::run_texsal(base + " -o '" + dir + "/r1'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("mesh1.csv"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--skip-bad"), std::string::npos) << r.err;
  EXPECT_FALSE(test::file_exists(dir + "/r1/best.pt"));
  fs::rename(dir + "/mesh1.csv", root + "/SaliencyMap/C/mesh1.csv");
  // Wrong line count.
  test::write_text(root + "/SaliencyMap/C/mesh2.csv", "0.5\n0.5\n");
  r = test::run_texsal(base + " -o '" + dir + "/r2'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("mesh2.csv"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("faces"), std::string::npos) << r.err;
  EXPECT_FALSE(test::file_exists(dir + "/r2/best.pt"));
  EXPECT_FALSE(test::file_exists(dir + "/r2/metrics.jsonl"));
  // A mesh that fails to load.
  test::write_text(root + "/MeshFile/C/mesh3/mesh3.obj", "v 0 0 0\nf 1 2 3 garbage\n");
  r = test::run_texsal(base + " -o '" + dir + "/r3'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("mesh3"), std::string::npos) << r.err;  // "(and 1 more bad meshes: mesh3)"
  // --skip-bad trains on the rest and says what it left out.
  r = test::run_texsal(base + " -o '" + dir + "/r4' --skip-bad");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("skipped"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("skipped 2 bad meshes"), std::string::npos) << r.out;
  EXPECT_TRUE(test::file_exists(dir + "/r4/best.pt"));
}

// ---- library level ------------------------------------------------------------------------------

nn::NetInputs random_inputs(int64_t f, uint64_t seed) {
  torch::manual_seed(static_cast<int64_t>(seed));
  nn::NetInputs x;
  x.centers = torch::randn({1, 3, f});
  x.normals = torch::randn({1, 3, f});
  x.corners = torch::randn({1, 9, f});
  x.neighbors = torch::randint(0, f, {1, f, 3}, torch::kInt64);
  x.ring_1 = torch::randint(0, f, {1, f, 3}, torch::kInt64);
  x.ring_2 = torch::randint(0, f, {1, f, 6}, torch::kInt64);
  x.ring_3 = torch::randint(0, f, {1, f, 12}, torch::kInt64);
  x.texture = torch::rand({1, 3, 24, 24});
  x.uv_grid = torch::rand({1, f, 9, 9, 3}) * 2 - 1;
  return x;
}

TEST(PackedBatch, EqualsTheStackedBatchInTrainMode) {
  nn::NetworkConfig c;
  c.width = 0.25;
  torch::manual_seed(0);
  nn::TexMeshSaliencyNet net(c);
  net->train();
  const nn::NetInputs a = random_inputs(50, 1), b = random_inputs(50, 2);
  nn::NetInputs stacked;
  stacked.centers = torch::cat({a.centers, b.centers});
  stacked.normals = torch::cat({a.normals, b.normals});
  stacked.corners = torch::cat({a.corners, b.corners});
  stacked.neighbors = torch::cat({a.neighbors, b.neighbors});
  stacked.ring_1 = torch::cat({a.ring_1, b.ring_1});
  stacked.ring_2 = torch::cat({a.ring_2, b.ring_2});
  stacked.ring_3 = torch::cat({a.ring_3, b.ring_3});
  stacked.texture = torch::cat({a.texture, b.texture});
  stacked.uv_grid = torch::cat({a.uv_grid, b.uv_grid});
  nn::NetInputs packed;
  packed.centers = torch::cat({a.centers, b.centers}, 2);
  packed.normals = torch::cat({a.normals, b.normals}, 2);
  packed.corners = torch::cat({a.corners, b.corners}, 2);
  packed.neighbors = torch::cat({a.neighbors, b.neighbors + 50}, 1);
  packed.ring_1 = torch::cat({a.ring_1, b.ring_1 + 50}, 1);
  packed.ring_2 = torch::cat({a.ring_2, b.ring_2 + 50}, 1);
  packed.ring_3 = torch::cat({a.ring_3, b.ring_3 + 50}, 1);
  packed.uv_grid = torch::cat({a.uv_grid, b.uv_grid}, 1);
  packed.textures = {a.texture, b.texture};
  packed.segments = {50, 50};
  torch::NoGradGuard no_grad;
  const torch::Tensor ys = net->forward(stacked).reshape({-1});
  const torch::Tensor yp = net->forward(packed).reshape({-1});
  EXPECT_LT((ys - yp).abs().max().item<float>(), 1e-5);
  // And a mesh's result depends on the other meshes of its batch only through BatchNorm: in
  // eval mode, packed equals each mesh on its own.
  net->eval();
  const torch::Tensor ya = net->forward(a).reshape({-1});
  const torch::Tensor yb = net->forward(b).reshape({-1});
  EXPECT_LT((torch::cat({ya, yb}) - net->forward(packed).reshape({-1})).abs().max().item<float>(),
            1e-5);
}

TEST(Checkpoint, PublishedReferenceRoundTripsBitExactly) {
  const std::string ref = test::reference_file("weights.pt");
  if (!test::file_exists(ref)) GTEST_FAIL() << "missing " << ref;
  const StateDict in = read_torch_state_dict(ref);
  nn::TexMeshSaliencyNet net;
  EXPECT_TRUE(nn::load_state_dict(net, in, ref));
  const std::string out = test::temp_dir("ckpt") + "/copy.pt";
  write_torch_state_dict(out, nn::state_dict_of(net, "module."));
  const StateDict back = read_torch_state_dict(out);
  ASSERT_EQ(back.tensors.size(), in.tensors.size());
  for (const ArchiveTensor& t : in.tensors) {
    const ArchiveTensor* u = back.find(t.name);
    ASSERT_NE(u, nullptr) << t.name;
    EXPECT_EQ(u->shape, t.shape) << t.name;
    if (t.dtype == TensorDType::kInt64) {
      EXPECT_EQ(u->to_int64(), t.to_int64()) << t.name;
    } else {
      EXPECT_EQ(u->to_float(), t.to_float()) << t.name;
    }
  }
}

TEST(Schedule, PublishedCosineAndPaperStep) {
  nn::TrainOptions o;
  EXPECT_NEAR(nn::learning_rate(o, 1), 1.000e-3, 1e-9);
  EXPECT_NEAR(nn::learning_rate(o, 50), 7.590e-4, 1e-7);
  EXPECT_NEAR(nn::learning_rate(o, 75), 5.105e-4, 1e-7);
  EXPECT_NEAR(nn::learning_rate(o, 100), 2.591e-4, 1e-7);
  EXPECT_NEAR(nn::learning_rate(o, 149), 4.39e-7, 1e-9);
  o.schedule = "step";
  EXPECT_NEAR(nn::learning_rate(o, 50), 1e-3, 1e-12);
  EXPECT_NEAR(nn::learning_rate(o, 51), 1e-4, 1e-12);
  EXPECT_NEAR(nn::learning_rate(o, 250), 1e-7, 1e-15);
}

}  // namespace
}  // namespace texsal

namespace texsal {
namespace {

// The CPU training path's patch sampler against grid_sample: values and the gradient w.r.t. the
// latent map, bilinear and nearest, with grid points outside the map (zero padding).
TEST(PatchSampler, EqualsGridSampleForwardAndBackward) {
  torch::manual_seed(4);
  const torch::Tensor latent = torch::rand({1, 5, 13, 17});
  const torch::Tensor grid = torch::rand({1, 30, 9, 9, 3}) * 2.4 - 1.2;  // some outside [-1, 1]
  grid.select(4, 2).zero_();
  for (bool bilinear : {true, false}) {
    const torch::Tensor a = latent.clone().requires_grad_(true);
    const torch::Tensor b = latent.clone().requires_grad_(true);
    namespace F = torch::nn::functional;
    const torch::Tensor ref =
        F::grid_sample(a.unsqueeze(2), grid,
                       F::GridSampleFuncOptions()
                           .mode(bilinear ? F::GridSampleFuncOptions::mode_t(torch::kBilinear)
                                          : F::GridSampleFuncOptions::mode_t(torch::kNearest))
                           .padding_mode(torch::kZeros)
                           .align_corners(true))[0]
            .transpose(0, 1);  // [F,C,9,9]
    const torch::Tensor got = nn::sample_patches_fast(b, grid, bilinear);
    EXPECT_TRUE(got.is_contiguous(torch::MemoryFormat::ChannelsLast));
    EXPECT_LT((ref - got).abs().max().item<float>(), 1e-6) << bilinear;
    const torch::Tensor w = torch::rand_like(ref);
    (ref * w).sum().backward();
    (got * w).sum().backward();
    EXPECT_LT((a.grad() - b.grad()).abs().max().item<float>(), 1e-5) << bilinear;
    EXPECT_GT(a.grad().abs().sum().item<float>(), 1.f);
  }
}

}  // namespace
}  // namespace texsal
