// Every model of the registry at every stage through `texsal train` and `texsal predict` on a
// small generated dataset (meshes of 1.2-1.7k faces, tiny widths, CPU, one thread): the training
// loss falls by at least 30 %, two runs with the same seed write bit-identical checkpoints, and a
// saved checkpoint predicts in a new process what the trainer evaluated. Labelled slow (minutes
// under the sanitizers): CI runs it once, in the plain build.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <random>

#include "support/blob_dataset.h"
#include "support/lat_long_sphere.h"
#include "support/test_helpers.h"
#include "texsal/nn/network_config.h"
#include "texsal/saliency/face_values.h"

namespace fs = std::filesystem;

namespace texsal {
namespace {

// ROOT/MeshFile/C/meshK/meshK.obj + SaliencyMap/C/meshK.csv: 5 wavy spheres of 1,216 to 1,680
// faces (every sampling level of the point models fits), each with a texture of red blobs; the
// target mixes the redness at the face's UV centroid with the height of its centre, so every
// stage has something to learn.
std::string model_dataset() {
  static std::mutex mutex;
  static std::string root;
  const std::lock_guard<std::mutex> lock(mutex);
  if (!root.empty()) return root;
  const std::string dir = test::temp_dir("models_dataset");
  std::mt19937 rng(11);
  for (int i = 0; i < 5; ++i) {
    TexturedMesh m = test::lat_long_sphere(32 + 2 * i, 20 + (i % 2), 32);
    const std::vector<float> red = test::paint_red_blobs(&m, rng);
    std::vector<float> target(m.num_faces());
    for (int f = 0; f < m.num_faces(); ++f) {
      float height = 0;
      for (int c = 0; c < 3; ++c) height += m.positions[3 * m.faces[3 * f + c] + 1] / 3.f;
      target[f] =
          0.05f + 0.45f * test::at_uv_centroid(m, f, red) + 0.2f * (1 + std::tanh(2 * height));
    }
    test::write_dataset_item(dir, "mesh" + std::to_string(i), m, target);
  }
  root = dir;
  return root;
}

struct Case {
  std::string model, stage;
};

void PrintTo(const Case& c, std::ostream* os) {
  *os << c.model << " at the " << c.stage << " stage";
}

std::string case_name(const testing::TestParamInfo<Case>& info) {
  std::string n = info.param.model + "_" + info.param.stage;
  for (char& c : n)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return n;
}

class ModelTraining : public testing::TestWithParam<Case> {};

TEST_P(ModelTraining, LossFallsSeededRunsAreBitIdenticalAndCheckpointsPredictTheSame) {
  const Case& c = GetParam();
  const std::string root = model_dataset();
  const std::string dir = test::temp_dir("models_train_" + case_name({c, 0}));
  // 4 training meshes (no validation: the last epoch is kept), 1 test mesh.
  const std::string args = "train --dataset '" + root + "' --model " + c.model + " --stage " +
                           c.stage +
                           " --epochs 6 --batch 2 --lr 0.003 --width 0.25 --texture-size 32 "
                           "--validation-fraction 0 --no-rotation --threads 1 --seed 4 -q -o '";
  const test::RunResult a = test::run_texsal(args + dir + "/a'");
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const auto log = test::read_jsonl(dir + "/a/metrics.jsonl");
  ASSERT_EQ(log.size(), 6u);
  const double first = log.front()["train_loss"], last = log.back()["train_loss"];
  std::printf("%s %s: train loss %.4f -> %.4f (%.0f %%)\n", c.model.c_str(), c.stage.c_str(), first,
              last, 100 * (1 - last / first));
  EXPECT_LT(last, 0.7 * first);

  const test::RunResult b = test::run_texsal(args + dir + "/b'");
  ASSERT_EQ(b.exit_code, 0) << b.err;
  const std::string ca = test::read_text(dir + "/a/last.pt"),
                    cb = test::read_text(dir + "/b/last.pt");
  ASSERT_GT(ca.size(), 1000u);
  EXPECT_TRUE(ca == cb) << "two seeded runs wrote different checkpoints";

  const nlohmann::json res = nlohmann::json::parse(test::read_text(dir + "/a/results.json"));
  EXPECT_EQ(res["model"].get<std::string>(), c.model);
  EXPECT_EQ(res["stage"].get<std::string>(), c.stage);
  ASSERT_EQ(res["test_items"].size(), 1u);
  const std::string name = res["test_items"][0]["name"];
  const test::RunResult p =
      test::run_texsal("predict '" + res["test_items"][0]["mesh"].get<std::string>() +
                       "' --weights '" + dir + "/a/best.pt' --threads 1 -o '" + dir + "/p.csv'");
  ASSERT_EQ(p.exit_code, 0) << p.err;
  const std::vector<float> pa = read_face_values(dir + "/p.csv");
  const std::vector<float> pb = read_face_values(dir + "/a/test_predictions/" + name + ".csv");
  ASSERT_EQ(pa.size(), pb.size());
  double worst = 0;
  for (size_t i = 0; i < pa.size(); ++i) worst = std::max(worst, std::abs(double(pa[i]) - pb[i]));
  EXPECT_LT(worst, 2e-6) << "a new process predicts other values than the trainer evaluated";
}

std::vector<Case> all_cases() {
  std::vector<Case> out;
  for (const std::string& m : nn::model_names())
    for (const char* s : {"geometry", "color", "texture"}) out.push_back({m, s});
  return out;
}

INSTANTIATE_TEST_SUITE_P(Models, ModelTraining, testing::ValuesIn(all_cases()), case_name);

}  // namespace
}  // namespace texsal
