// Evaluation over many meshes: per-mesh reports, means with undefined metrics counted, the
// published pooled SE, seeding, JSON and the paper's Markdown table.
#include "texsal/saliency/evaluation.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "texsal/mesh/error.h"

namespace texsal {
namespace {

TEST(Evaluation, HandComputedCcAndSe) {
  // p - mean = (-1.5, -0.5, 0.5, 1.5), g - mean = (-1.5, 0.5, -0.5, 1.5): sum of products 4,
  // sums of squares 5 and 5: CC = 0.8. SE = (0 + 1 + 1 + 0) / 4 = 0.5.
  const MeshEvaluation m = evaluate_mesh("tiny", {1, 2, 3, 4}, {1, 3, 2, 4});
  EXPECT_EQ(m.name, "tiny");
  EXPECT_EQ(m.faces, 4);
  EXPECT_NEAR(m.unweighted.cc.value, 0.8, 1e-9);
  EXPECT_TRUE(m.unweighted.cc.defined);
  EXPECT_NEAR(m.unweighted.se.value, 0.5, 1e-9);
  EXPECT_FALSE(m.has_fixations);
  EXPECT_FALSE(m.has_areas);
  EXPECT_TRUE(m.warnings.empty());  // "no fixation map" is not a warning when none was given
}

TEST(Evaluation, MeansAndPublishedPooledSe) {
  const MeshEvaluation a = evaluate_mesh("a", {1, 2, 3, 4}, {1, 3, 2, 4});  // SE 0.5, CC 0.8
  const MeshEvaluation b = evaluate_mesh("b", {0, 1}, {1, 1});              // SE 0.5... see below
  // b: gt constant -> CC undefined, fallback 0. SE = (1 + 0) / 2 = 0.5.
  const MeshEvaluation c = evaluate_mesh("c", {0, 0}, {1, 1});  // SE 1, pred and gt constant
  const EvaluationSummary s = summarize({a, b, c}, "Texture");
  EXPECT_EQ(s.label, "Texture");
  ASSERT_EQ(s.meshes.size(), 3u);
  EXPECT_NEAR(s.mean.cc.value, 0.8 / 3, 1e-9);  // fallbacks enter the mean
  EXPECT_EQ(s.mean.cc.meshes, 3);
  EXPECT_EQ(s.mean.cc.undefined, 2);
  EXPECT_NEAR(s.mean.se.value, (0.5 + 0.5 + 1.0) / 3, 1e-9);
  // Pooled over all 8 faces: (4 * 0.5 + 2 * 0.5 + 2 * 1) / 8.
  EXPECT_NEAR(s.mean.se_pooled, 5.0 / 8, 1e-9);
  EXPECT_EQ(s.mean.nss.meshes, 0);
  EXPECT_FALSE(s.has_fixations);
  EXPECT_FALSE(s.has_areas);
  // Warnings carry the mesh name.
  ASSERT_FALSE(s.warnings.empty());
  EXPECT_EQ(s.warnings[0].rfind("b: CC: ", 0), 0u) << s.warnings[0];
  bool c_sim = false;
  for (const std::string& w : s.warnings) c_sim = c_sim || w.rfind("c: SIM: ", 0) == 0;
  EXPECT_TRUE(c_sim);
}

TEST(Evaluation, FixationsAndSeededBorji) {
  std::vector<float> pred(200), gt(200), fix(200, 0.0f);
  for (int i = 0; i < 200; ++i) {
    pred[i] = static_cast<float>(i % 17) / 16.0f;
    gt[i] = static_cast<float>((i * 7) % 23) / 22.0f;
    if (i % 17 >= 14) fix[i] = 1.0f;  // fixated where pred is high
  }
  EvaluationOptions o;
  o.seed = 7;
  const MeshEvaluation m1 = evaluate_mesh("m", pred, gt, fix, {}, o);
  const MeshEvaluation m2 = evaluate_mesh("m", pred, gt, fix, {}, o);
  EXPECT_TRUE(m1.has_fixations);
  EXPECT_EQ(m1.unweighted.auc_borji.value, m2.unweighted.auc_borji.value);
  EXPECT_GT(m1.unweighted.auc_borji.value, 0.8);
  EXPECT_GT(m1.unweighted.auc_judd.value, 0.9);
  EXPECT_GT(m1.unweighted.nss.value, 1.0);
  EXPECT_NE(mesh_seed(7, "m"), mesh_seed(7, "n"));
  EXPECT_NE(mesh_seed(7, "m"), mesh_seed(8, "m"));
  EXPECT_EQ(mesh_seed(7, "m"), mesh_seed(7, "m"));
  // A mesh's AUC-Borji does not depend on the other meshes or their order.
  const EvaluationSummary s1 = summarize({m1, evaluate_mesh("x", gt, pred, fix, {}, o)});
  const EvaluationSummary s2 = summarize({evaluate_mesh("x", gt, pred, fix, {}, o), m2});
  EXPECT_EQ(s1.meshes[0].unweighted.auc_borji.value, s2.meshes[1].unweighted.auc_borji.value);
  EXPECT_NEAR(s1.mean.auc_borji.value, s2.mean.auc_borji.value, 1e-15);
  EXPECT_TRUE(s1.has_fixations);
  EXPECT_EQ(s1.mean.nss.meshes, 2);
  // Another seed gives (slightly) different Borji samples.
  o.seed = 8;
  EXPECT_NE(evaluate_mesh("m", pred, gt, fix, {}, o).unweighted.auc_borji.value,
            m1.unweighted.auc_borji.value);
}

TEST(Evaluation, AreaWeighted) {
  const std::vector<float> p{1, 2, 3, 4}, g{1, 3, 2, 4};
  const MeshEvaluation equal = evaluate_mesh("e", p, g, {}, {2, 2, 2, 2});
  ASSERT_TRUE(equal.has_areas);
  EXPECT_NEAR(equal.area_weighted.cc.value, equal.unweighted.cc.value, 1e-9);
  EXPECT_NEAR(equal.area_weighted.se.value, 0.5, 1e-9);
  // Only the faces with errors weigh: SE = (1*1 + 1*1) / (0 + 1 + 1 + 0).
  const MeshEvaluation skew = evaluate_mesh("s", p, g, {}, {0, 1, 1, 0});
  EXPECT_NEAR(skew.area_weighted.se.value, 1.0, 1e-9);
  const EvaluationSummary s = summarize({equal, skew});
  EXPECT_TRUE(s.has_areas);
  EXPECT_NEAR(s.mean_area_weighted.se.value, 0.75, 1e-9);
  EXPECT_NEAR(s.mean_area_weighted.se_pooled, 0.75, 1e-9);
  EXPECT_NEAR(s.mean.se_pooled, 0.5, 1e-9);
  // Some meshes with areas, some without: an error.
  EXPECT_THROW(summarize({equal, evaluate_mesh("n", p, g)}), InvalidInputError);
}

TEST(Evaluation, SizeErrorsNameTheMesh) {
  try {
    evaluate_mesh("Apple", {1, 2, 3}, {1, 2, 3, 4});
    FAIL();
  } catch (const InvalidInputError& e) {
    EXPECT_NE(
        std::string(e.what()).find("Apple: the prediction has 3 values but the ground truth 4"),
        std::string::npos)
        << e.what();
  }
  EXPECT_THROW(evaluate_mesh("a", {1, 2}, {1, 2}, {1}), InvalidInputError);
  EXPECT_THROW(evaluate_mesh("a", {1, 2}, {1, 2}, {}, {1, 2, 3}), InvalidInputError);
  try {
    evaluate_mesh("Pear", {-1, 2}, {1, 2});  // negative values for SIM / KLD
    FAIL();
  } catch (const InvalidInputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("Pear: ", 0), 0u) << e.what();
  }
}

TEST(Evaluation, JsonKeys) {
  const MeshEvaluation a =
      evaluate_mesh("a", {1, 2, 3, 4}, {1, 3, 2, 4}, {0, 0, 1, 1}, {1, 1, 1, 1});
  const nlohmann::json j = evaluation_json(summarize({a}, "Ours"));
  EXPECT_EQ(j["label"], "Ours");
  ASSERT_EQ(j["meshes"].size(), 1u);
  EXPECT_EQ(j["meshes"][0]["name"], "a");
  EXPECT_EQ(j["meshes"][0]["faces"], 4);
  for (const char* k : {"cc", "sim", "kld", "se", "nss", "auc_judd", "auc_borji"}) {
    EXPECT_TRUE(j["meshes"][0]["metrics"][k].contains("value")) << k;
    EXPECT_TRUE(j["meshes"][0]["metrics"][k].contains("defined")) << k;
    EXPECT_TRUE(j["meshes"][0]["area_weighted"].contains(k)) << k;
    EXPECT_EQ(j["mean"][k]["meshes"], 1) << k;
    EXPECT_TRUE(j["mean_area_weighted"].contains(k)) << k;
  }
  EXPECT_NEAR(j["mean"]["cc"]["value"].get<double>(), 0.8, 1e-9);
  EXPECT_NEAR(j["mean"]["se_pooled"].get<double>(), 0.5, 1e-9);
  EXPECT_TRUE(j["warnings"].is_array());
  // Without fixations the fixation metrics are left out, not reported as fallbacks.
  const nlohmann::json k = evaluation_json(summarize({evaluate_mesh("b", {1, 2}, {2, 1})}));
  EXPECT_FALSE(k["mean"].contains("nss"));
  EXPECT_FALSE(k["meshes"][0]["metrics"].contains("auc_borji"));
  EXPECT_FALSE(k.contains("mean_area_weighted"));
}

TEST(Evaluation, MarkdownTableInThePapersLayout) {
  const EvaluationSummary tex =
      summarize({evaluate_mesh("a", {1, 2, 3, 4}, {1, 3, 2, 4})}, "Texture");
  // SIM: (0, 1/6, 1/3, 1/2) vs (0, 1/3, 1/6, 1/2) -> 5/6; KLD: 0.3 ln 1.5 + 0.2 ln(2/3) = 0.1
  // ln 1.5.
  std::string t = markdown_table({tex});
  EXPECT_EQ(t,
            "| Method | CC↑ | SIM↑ | KLD↓ | SE↓ |\n"
            "|---|---:|---:|---:|---:|\n"
            "| Texture | 0.8000 | 0.8333 | 0.0405 | 0.5000 |\n");
  const EvaluationSummary fix =
      summarize({evaluate_mesh("a", {1, 2, 3, 4}, {1, 3, 2, 4}, {0, 0, 0, 1})}, "With fixations");
  t = markdown_table({tex, fix});
  EXPECT_NE(t.find("| Method | CC↑ | SIM↑ | KLD↓ | SE↓ | NSS↑ | AUC-J↑ | AUC-B↑ |\n"),
            std::string::npos)
      << t;
  EXPECT_NE(t.find("| Texture | 0.8000 |"), std::string::npos) << t;
  EXPECT_NE(t.find(" | 0.5000 | - | - | - |\n"), std::string::npos) << t;
  EXPECT_NE(t.find("| With fixations | 0.8000 |"), std::string::npos) << t;
  // Area-weighted table of runs without areas: dashes.
  EXPECT_NE(markdown_table({tex}, true).find("| Texture | - | - | - | - |"), std::string::npos);
  // The text table: one row per mesh and the mean.
  const std::string text = text_table(fix);
  EXPECT_NE(text.find("mean (1 meshes)"), std::string::npos) << text;
  EXPECT_NE(text.find("AUC-B"), std::string::npos) << text;
}

}  // namespace
}  // namespace texsal
