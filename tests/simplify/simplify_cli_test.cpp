// `texsal simplify` end to end: outputs, the report, provenance, carried saliency, and bad input
// giving one clear line, a non-zero exit and no output file.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "support/test_helpers.h"
#include "texsal/mesh/image.h"
#include "texsal/mesh/mesh_io.h"

namespace texsal {
namespace {

std::string spot() {
  return test::corpus_mesh("keenan-crane/spot/spot_textured.obj");
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string line;
  while (std::getline(ss, line)) out.push_back(line);
  return out;
}

std::string saliency_csv(const std::string& dir, int n) {
  std::string text;
  for (int i = 0; i < n; ++i) text += std::to_string((i % 100) / 100.0) + "\n";
  return test::write_text(dir + "/s.csv", text);
}

TEST(SimplifyCli, WritesMeshReportProvenanceAndCarriedSaliency) {
  const std::string dir = test::temp_dir("simplify-cli");
  const std::string sal = saliency_csv(dir, 5856);
  const test::RunResult r =
      test::run_texsal("simplify '" + spot() + "' --faces 2000 --saliency " + sal + " -o " + dir +
                       "/out/spot.obj --report " + dir + "/r.json --provenance " + dir + "/p.csv");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const TexturedMesh out = load_mesh(dir + "/out/spot.obj");
  EXPECT_EQ(out.num_faces(), 2000);
  EXPECT_EQ(out.images.size(), 1u);  // the original texture, copied beside the OBJ
  EXPECT_EQ(out.face_uvs.size(), out.faces.size());
  const nlohmann::json j = nlohmann::json::parse(test::read_text(dir + "/r.json"));
  EXPECT_EQ(j["output_faces"], 2000);
  EXPECT_EQ(j["stop_reason"], "target reached");
  EXPECT_GT(j["quality"]["hausdorff"].get<double>(), 0.0);
  EXPECT_LT(j["quality"]["hausdorff"].get<double>(), 0.02);
  EXPECT_LE(j["quality"]["rms"].get<double>(), j["quality"]["hausdorff"].get<double>());
  EXPECT_TRUE(j["quality"].contains("saliency_weighted_rms"));
  const std::vector<std::string> prov = lines(test::read_text(dir + "/p.csv"));
  ASSERT_EQ(prov.size(), 2000u);
  std::set<long> seen;
  for (const std::string& p : prov) {
    const long f = std::stol(p);
    EXPECT_GE(f, 0);
    EXPECT_LT(f, 5856);
    seen.insert(f);
  }
  EXPECT_EQ(seen.size(), 2000u);  // each output face has its own origin
  const std::vector<std::string> carried = lines(test::read_text(dir + "/out/spot.saliency.csv"));
  ASSERT_EQ(carried.size(), 2000u);
  for (const std::string& v : carried) {
    EXPECT_GE(std::stod(v), 0.0);
    EXPECT_LE(std::stod(v), 0.99 + 1e-6);
  }
}

TEST(SimplifyCli, PictureShowsInputSaliencyAndOutputSideBySide) {
  const std::string dir = test::temp_dir("simplify-cli-picture");
  const test::RunResult r = test::run_texsal("simplify '" + spot() + "' --faces 800 --predict -o " +
                                             dir + "/s.obj --picture " + dir + "/cmp.png");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Image png = load_image(dir + "/cmp.png");
  // Three 512-pixel panels (input, saliency, output) with 12-pixel margins and a caption row.
  ASSERT_EQ(png.width, 3 * 512 + 4 * 12);
  ASSERT_EQ(png.height, 512 + 26 + 2 * 12);
  ASSERT_EQ(png.channels, 3);
  // Edge pixels are drawn at 0.45 of the shaded colour: the 800-face output has far fewer than
  // the 5,856-face input. Count pixels much darker than their brightest 4-neighbour per panel.
  auto dark = [&](int panel) {
    auto lum = [&](int x, int y) {
      const uint8_t* p = png.pixel(x, y);
      return p[0] + p[1] + p[2];
    };
    int n = 0;
    const int x0 = 12 + panel * (512 + 12), y0 = 12 + 26;
    for (int y = y0 + 1; y < y0 + 511; ++y)
      for (int x = x0 + 1; x < x0 + 511; ++x) {
        const int around = std::max({lum(x - 1, y), lum(x + 1, y), lum(x, y - 1), lum(x, y + 1)});
        n += 10 * lum(x, y) < 7 * around;
      }
    return n;
  };
  const int input_dark = dark(0), output_dark = dark(2);
  EXPECT_GT(input_dark, 2 * output_dark) << input_dark << " vs " << output_dark;
  EXPECT_GT(output_dark, 1000);  // the output is drawn, not blank
  // The saliency panel is a heat map: its pixels are coloured, not the texture's greys.
  int coloured = 0;
  for (int y = 12 + 26; y < 12 + 26 + 512; ++y)
    for (int x = 12 + 524; x < 12 + 524 + 512; ++x) {
      const uint8_t* p = png.pixel(x, y);
      coloured += std::max({p[0], p[1], p[2]}) - std::min({p[0], p[1], p[2]}) > 60;
    }
  EXPECT_GT(coloured, 20000);
  // Not a PNG name: one line, nothing written.
  const test::RunResult bad = test::run_texsal("simplify '" + spot() + "' --faces 800 -o " + dir +
                                               "/t.obj --picture " + dir + "/cmp.jpg");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("--picture writes a .png"), std::string::npos) << bad.err;
  EXPECT_FALSE(std::filesystem::exists(dir + "/t.obj"));
}

TEST(SimplifyCli, ViewPageShowsInputAndOutputWithTheirSaliency) {
  const std::string dir = test::temp_dir("simplify-cli-view");
  const test::RunResult r = test::run_texsal("simplify '" + spot() + "' --faces 800 --predict -o " +
                                             dir + "/s.obj --view " + dir + "/s.html");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string html = test::read_text(dir + "/s.html");
  const size_t at = html.find("id=\"texsal-meta\">");
  ASSERT_NE(at, std::string::npos);
  const size_t begin = html.find('>', at) + 1;
  const nlohmann::json meta =
      nlohmann::json::parse(html.substr(begin, html.find("</script>", begin) - begin));
  ASSERT_EQ(meta["models"].size(), 2u);
  EXPECT_EQ(meta["models"][0]["faces"], 5856);
  EXPECT_EQ(meta["models"][1]["faces"], 800);
  EXPECT_EQ(meta["models"][1]["name"], "output, 800 faces");
  EXPECT_EQ(meta["models"][0]["maps"][0]["label"], "saliency");
  EXPECT_EQ(meta["models"][1]["maps"][0]["label"], "saliency");
  EXPECT_EQ(meta["images"].size(), 1u);  // the output's copy of the texture is not sent twice
  const test::RunResult bad = test::run_texsal("simplify '" + spot() + "' --faces 800 -o " + dir +
                                               "/t.obj --view " + dir + "/t.png");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("--view writes an .html page"), std::string::npos) << bad.err;
  EXPECT_FALSE(std::filesystem::exists(dir + "/t.obj"));
}

TEST(SimplifyCli, ThreadsFlagGivesTheSameMesh) {
  const std::string dir = test::temp_dir("simplify-cli-threads");
  for (const char* t : {"1", "2"}) {
    const test::RunResult r = test::run_texsal("simplify '" + spot() + "' --faces 1500 --threads " +
                                               t + " -o " + dir + "/t" + t + "/spot.obj");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  const std::string one = test::read_text(dir + "/t1/spot.obj");
  EXPECT_EQ(one.size(), test::read_text(dir + "/t2/spot.obj").size());
  EXPECT_TRUE(one == test::read_text(dir + "/t2/spot.obj"));  // byte for byte
  EXPECT_EQ(load_mesh(dir + "/t1/spot.obj").num_faces(), 1500);
  const test::RunResult bad =
      test::run_texsal("simplify '" + spot() + "' --faces 1500 --threads -1 -o " + dir + "/b.obj");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find("--threads -1 must be >= 0"), std::string::npos) << bad.err;
}

TEST(SimplifyCli, PartsFlagChoosesTheFirstPhaseAndTheReportCountsIt) {
  // spot to 1,500 faces has 4,356 faces to go: with the default 4 parts most collapses are made
  // in the first phase, with --parts 1 none (one global order, another mesh).
  const std::string dir = test::temp_dir("simplify-cli-parts");
  for (const char* p : {"1", "4"}) {
    const test::RunResult r =
        test::run_texsal("simplify '" + spot() + "' --faces 1500 --parts " + p + " -o " + dir +
                         "/p" + p + ".obj --report " + dir + "/p" + p + ".json");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  const nlohmann::json one = nlohmann::json::parse(test::read_text(dir + "/p1.json"));
  const nlohmann::json four = nlohmann::json::parse(test::read_text(dir + "/p4.json"));
  EXPECT_EQ(one["part_collapses"].get<int64_t>(), 0);
  EXPECT_GT(four["part_collapses"].get<int64_t>(), four["collapses"].get<int64_t>() / 2);
  EXPECT_EQ(four["output_faces"].get<int64_t>(), 1500);
  EXPECT_NE(test::read_text(dir + "/p1.obj"), test::read_text(dir + "/p4.obj"));
  const test::RunResult bad =
      test::run_texsal("simplify '" + spot() + "' --faces 1500 --parts 65 -o " + dir + "/b.obj");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("65 parts is outside 1 to 64"), std::string::npos) << bad.err;
  EXPECT_FALSE(std::filesystem::exists(dir + "/b.obj"));
}

TEST(SimplifyCli, GlbOutputWithRatio) {
  const std::string dir = test::temp_dir("simplify-glb");
  const test::RunResult r =
      test::run_texsal("simplify '" + test::corpus_mesh("gltf-sample-assets/Duck/Duck.glb") +
                       "' --ratio 0.25 -o " + dir + "/duck.glb");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const TexturedMesh out = load_mesh(dir + "/duck.glb");
  EXPECT_NEAR(out.num_faces(), 1053, 11);  // 25 % of 4212, within 1 %
  EXPECT_EQ(out.images.size(), 1u);
}

TEST(SimplifyCli, PredictComputesTheSaliencyFirst) {
  const std::string dir = test::temp_dir("simplify-predict");
  const test::RunResult r = test::run_texsal(
      "simplify '" + test::corpus_mesh("gltf-sample-assets/Duck/Duck.glb") +
      "' --faces 1000 --predict=geometry -o " + dir + "/duck.obj --report " + dir + "/r.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(test::read_text(dir + "/r.json"));
  EXPECT_EQ(j["saliency"], "predicted (geometry)");
  EXPECT_EQ(j["output_faces"], 1000);
  EXPECT_EQ(lines(test::read_text(dir + "/duck.saliency.csv")).size(), 1000u);
  const test::RunResult bad =
      test::run_texsal("simplify '" + test::corpus_mesh("gltf-sample-assets/Duck/Duck.glb") +
                       "' --faces 1000 --predict=bogus -o " + dir + "/bad.obj");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find("--predict 'bogus' is unknown"), std::string::npos) << bad.err;
  EXPECT_FALSE(test::file_exists(dir + "/bad.obj"));
}

void expect_clean_failure(const test::RunResult& r, const std::string& needle,
                          const std::string& out_path) {
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
  EXPECT_EQ(lines(r.err).size(), 1u) << r.err;
  EXPECT_FALSE(test::file_exists(out_path)) << out_path;
}

TEST(SimplifyCli, BadInputGivesOneLineAndNoOutput) {
  const std::string dir = test::temp_dir("simplify-bad");
  const std::string out = dir + "/o.obj";
  // Saliency CSV of the wrong length.
  const std::string short_csv = saliency_csv(dir, 100);
  expect_clean_failure(test::run_texsal("simplify '" + spot() + "' --faces 100 --saliency " +
                                        short_csv + " -o " + out),
                       "100 values but the mesh has 5856 faces", out);
  // Target larger than the input.
  expect_clean_failure(test::run_texsal("simplify '" + spot() + "' --faces 9000 -o " + out),
                       "9000 faces is more than the mesh's 5856 faces", out);
  // Ratio out of range, and no target at all.
  expect_clean_failure(test::run_texsal("simplify '" + spot() + "' --ratio 2 -o " + out),
                       "outside (0, 1]", out);
  expect_clean_failure(test::run_texsal("simplify '" + spot() + "' -o " + out),
                       "exactly one of --faces N or --ratio R", out);
  // A negative Hausdorff guard.
  expect_clean_failure(
      test::run_texsal("simplify '" + spot() + "' --faces 100 --hausdorff-guard -1 -o " + out),
      "--hausdorff-guard", out);
  // An empty mesh.
  const std::string empty = test::write_text(dir + "/empty.obj", "# nothing\nv 0 0 0\n");
  expect_clean_failure(test::run_texsal("simplify " + empty + " --faces 10 -o " + out), "empty.obj",
                       out);
  // A wrong output format.
  expect_clean_failure(
      test::run_texsal("simplify '" + spot() + "' --faces 10 -o " + dir + "/o.ply"),
      "o.ply: write the simplified mesh as .obj", dir + "/o.ply");
}

TEST(SimplifyCli, NonManifoldInputIsSimplifiedAndReported) {
  // Two quads strips sharing one edge with a third fin triangle: a non-manifold edge.
  const std::string dir = test::temp_dir("simplify-nm");
  std::string obj;
  for (int i = 0; i <= 8; ++i)
    obj += "v " + std::to_string(i) + " 0 0\nv " + std::to_string(i) + " 1 0\n";
  obj += "v 4 0.5 1\n";  // fin apex, vertex 19
  for (int i = 0; i < 8; ++i) {
    const int a = 2 * i + 1, b = a + 1, c = a + 2, d = a + 3;
    obj += "f " + std::to_string(a) + " " + std::to_string(c) + " " + std::to_string(d) + "\n";
    obj += "f " + std::to_string(a) + " " + std::to_string(d) + " " + std::to_string(b) + "\n";
  }
  obj += "f 9 10 19\n";  // on the edge (4,0)-(4,1), shared by two strip triangles
  test::write_text(dir + "/nm.obj", obj);
  const test::RunResult r = test::run_texsal(
      "simplify " + dir + "/nm.obj --faces 8 --unlock-boundary -o " + dir + "/o.obj");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("non-manifold edges: their vertices were kept fixed"), std::string::npos)
      << r.out;
  const TexturedMesh out = load_mesh(dir + "/o.obj");
  EXPECT_LT(out.num_faces(), 17);
}

}  // namespace
}  // namespace texsal
