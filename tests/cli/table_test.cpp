// `texsal table` end to end on run folders written here in the layout of `texsal train`
// (RUN/results.json, RUN/test_predictions/<name>.csv) with real meshes of the test corpus: the
// Markdown layout (stage groups, row order, bold best, empty cells), the JSON values, incomplete
// and duplicate runs, and the comparison figure.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "support/test_helpers.h"
#include "texsal/mesh/image.h"
#include "texsal/mesh/mesh_io.h"

namespace fs = std::filesystem;

namespace texsal {
namespace {

std::string q(const std::string& s) {
  return "'" + s + "'";
}

int count_lines(const std::string& s) {
  return static_cast<int>(std::count(s.begin(), s.end(), '\n'));
}

std::vector<std::string> split_lines(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

void expect_one_line_failure(const test::RunResult& r, const std::string& needle) {
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_EQ(r.err.rfind("texsal: error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
}

/// A test mesh of the corpus: its face count and a smooth ground-truth map (the height of each
/// face's centroid), written to a CSV.
struct Item {
  std::string name, rel, mesh, target;
  long faces = 0;
  std::vector<float> gt;
};

std::string csv(const std::vector<float>& v) {
  std::string s;
  char buf[32];
  for (float x : v) {
    std::snprintf(buf, sizeof buf, "%.6f\n", x);
    s += buf;
  }
  return s;
}

Item make_item(const std::string& name, const std::string& rel, const std::string& dir) {
  Item it;
  it.name = name;
  it.rel = rel;
  it.mesh = test::corpus_mesh(rel);
  LoadOptions lo;
  lo.load_images = false;
  lo.require_images = false;
  const TexturedMesh m = load_mesh(it.mesh, lo);
  it.faces = m.num_faces();
  float lo_y = 1e30f, hi_y = -1e30f;
  for (int32_t f = 0; f < m.num_faces(); ++f) {
    float y = 0;
    for (int c = 0; c < 3; ++c) y += m.position(m.faces[3 * f + c]).y() / 3;
    it.gt.push_back(y);
    lo_y = std::min(lo_y, y);
    hi_y = std::max(hi_y, y);
  }
  for (float& v : it.gt) v = (v - lo_y) / (hi_y - lo_y);
  it.target = test::write_text(dir + "/gt/" + name + ".csv", csv(it.gt));
  return it;
}

/// Where a run's model and stage are written: at the top level (texsal train from now on), or
/// only in the "network" record (older runs; no "model" there means texmeshnet).
enum class Where { kTop, kNetwork, kNetworkDefaultModel };

struct RunSpec {
  std::string model, stage;
  Where where = Where::kTop;
  double cc = 0, sim = 0, kld = 0, se = 0;
  /// The prediction of each item as a function of its ground truth value.
  float (*pred)(float gt) = nullptr;
  bool relative_paths = false;  ///< mesh paths relative to "dataset_root"
};

void write_run(const std::string& dir, const RunSpec& s, const std::vector<Item>& items) {
  nlohmann::json network = {{"stage", s.stage}, {"spatial", true}, {"width", 1.0}, {"depth", 2}};
  nlohmann::json j;
  j["label"] = s.model + " " + s.stage;
  if (s.where == Where::kTop) {
    j["model"] = s.model;
    j["stage"] = s.stage;
  }
  if (s.where != Where::kNetworkDefaultModel && s.model != "texmeshnet") network["model"] = s.model;
  j["network"] = network;
  j["best_epoch"] = 7;
  j["train_meshes"] = 8;
  j["validation_meshes"] = 1;
  j["test_meshes"] = static_cast<int>(items.size());
  j["skipped"] = nlohmann::json::array();
  nlohmann::json meshes = nlohmann::json::array();
  for (const Item& it : items) {
    meshes.push_back({{"name", it.name},
                      {"faces", it.faces},
                      {"has_fixations", false},
                      {"metrics", {{"cc", {{"value", s.cc}, {"defined", true}}}}},
                      {"warnings", nlohmann::json::array()}});
  }
  auto mean = [](double v) {
    return nlohmann::json{{"value", v}, {"meshes", 2}, {"undefined", 0}};
  };
  // The per-mesh mean SE differs from the pooled one: the table must show the pooled (published).
  j["test"] = {{"label", j["label"]},
               {"meshes", meshes},
               {"mean",
                {{"cc", mean(s.cc)},
                 {"sim", mean(s.sim)},
                 {"kld", mean(s.kld)},
                 {"se", mean(0.999)},
                 {"se_pooled", s.se}}},
               {"warnings", nlohmann::json::array()}};
  if (s.relative_paths) j["dataset_root"] = test::corpus_dir() + "/meshes";
  j["test_items"] = nlohmann::json::array();
  for (const Item& it : items) {
    j["test_items"].push_back(
        {{"name", it.name}, {"mesh", s.relative_paths ? it.rel : it.mesh}, {"target", it.target}});
    if (s.pred != nullptr) {
      std::vector<float> p;
      for (float g : it.gt) p.push_back(s.pred(g));
      test::write_text(dir + "/test_predictions/" + it.name + ".csv", csv(p));
    }
  }
  test::write_text(dir + "/metrics.jsonl", "{\"epoch\": 1}\n");
  test::write_text(dir + "/results.json", j.dump(2) + "\n");
}

float affine(float g) {
  return 3 * g + 1;  // the ground truth up to scale and offset: the same picture
}
float flipped(float g) {
  return 1 - g * g;
}
float constant(float) {
  return 0.25f;
}

/// Four models at two stages (plus a model texsal does not know, at the third): the figures are
/// chosen so that each column's best is known.
struct Fixture {
  std::string dir, runs;
  std::vector<Item> items;
  Fixture() {
    dir = test::temp_dir("table");
    runs = dir + "/runs";
    items = {make_item("spot", "keenan-crane/spot/spot_triangulated.obj", dir),
             make_item("duck", "gltf-sample-assets/Duck/Duck.glb", dir)};
    // geometry: ours best in CC and SE, meshnet in SIM and KLD.
    write_run(
        runs + "/ours-geometry",
        {"texmeshnet", "geometry", Where::kNetworkDefaultModel, 0.61, 0.52, 0.70, 0.030, affine},
        items);
    write_run(runs + "/meshnet-geometry",
              {"meshnet", "geometry", Where::kNetwork, 0.55, 0.58, 0.65, 0.040, flipped}, items);
    // texture: ours best everywhere except a tie at 3 decimals in SIM (0.6001 and 0.6004).
    write_run(runs + "/ours-texture",
              {"texmeshnet", "texture", Where::kTop, 0.7123, 0.6001, 0.5012, 0.0204, affine, true},
              items);
    write_run(runs + "/pointnet-texture",
              {"pointnet", "texture", Where::kTop, 0.40, 0.6004, 0.90, 0.050, constant}, items);
    // color: a model of someone's own, not in the registry.
    write_run(runs + "/mine-color",
              {"my-model", "color", Where::kTop, 0.33, 0.44, 0.55, 0.066, flipped}, items);
  }
};

TEST(TableCli, MarkdownHasTheStageGroupsRowOrderBoldBestAndEmptyCells) {
  const Fixture fx;
  const std::string out = fx.dir + "/out/table";
  const test::RunResult r = test::run_texsal("table " + q(fx.runs) + " -o " + q(out));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  const std::string md = test::read_text(out + ".md");
  EXPECT_NE(r.out.find(md), std::string::npos) << r.out;  // also printed
  const std::vector<std::string> l = split_lines(md);
  ASSERT_GE(l.size(), 7u) << md;
  EXPECT_EQ(l[0], "| Model | Geometry | | | | Color | | | | Texture | | | |");
  EXPECT_EQ(l[1], "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
  EXPECT_EQ(l[2],
            "| | CC↑ | SIM↑ | KLD↓ | SE↓ | CC↑ | SIM↑ | KLD↓ | SE↓ | CC↑ | SIM↑ | KLD↓ | SE↓ |");
  // Registry order (texmeshnet, pointnet, ..., meshnet), then unknown models; SE is the pooled.
  EXPECT_EQ(l[3],
            "| Ours (TexMeshSaliency) | **0.610** | 0.520 | 0.700 | **0.030** | | | | | "
            "**0.712** | **0.600** | **0.501** | **0.020** |");
  EXPECT_EQ(l[4], "| PointNet | | | | | | | | | 0.400 | **0.600** | 0.900 | 0.050 |");
  EXPECT_EQ(l[5], "| MeshNet | 0.550 | **0.580** | **0.650** | 0.040 | | | | | | | | |");
  EXPECT_EQ(l[6], "| my-model | | | | | **0.330** | **0.440** | **0.550** | **0.066** | | | | |");
  EXPECT_TRUE(l.size() == 7 || l[7].empty()) << md;  // then only the notes
  EXPECT_EQ(md.find("0.999"), std::string::npos) << md;
  EXPECT_NE(md.find("lower is better"), std::string::npos) << md;
}

TEST(TableCli, JsonHoldsTheValuesRunsAndBest) {
  const Fixture fx;
  const std::string out = fx.dir + "/t";
  // Runs named one by one (not through their parent folder) give the same table.
  std::string args;
  for (const char* r :
       {"mine-color", "pointnet-texture", "ours-texture", "meshnet-geometry", "ours-geometry"})
    args += " " + q(fx.runs + "/" + r);
  const test::RunResult r = test::run_texsal("table" + args + " -o " + q(out + ".json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(test::file_exists(out + ".json.json"));
  const nlohmann::json j = nlohmann::json::parse(test::read_text(out + ".json"));
  ASSERT_EQ(j["columns"].size(), 12u);
  EXPECT_EQ(j["columns"][0],
            nlohmann::json({{"stage", "geometry"}, {"metric", "CC"}, {"better", "higher"}}));
  EXPECT_EQ(j["columns"][11],
            nlohmann::json({{"stage", "texture"}, {"metric", "SE"}, {"better", "lower"}}));
  ASSERT_EQ(j["rows"].size(), 4u);
  EXPECT_EQ(j["rows"][0]["model"], "texmeshnet");
  EXPECT_EQ(j["rows"][1]["model"], "pointnet");
  EXPECT_EQ(j["rows"][2]["model"], "meshnet");
  EXPECT_EQ(j["rows"][3]["model"], "my-model");
  const nlohmann::json& ours = j["rows"][0]["stages"];
  EXPECT_TRUE(ours["color"].is_null());
  EXPECT_DOUBLE_EQ(ours["texture"]["CC"].get<double>(), 0.7123);
  EXPECT_DOUBLE_EQ(ours["texture"]["SIM"].get<double>(), 0.6001);
  EXPECT_DOUBLE_EQ(ours["texture"]["KLD"].get<double>(), 0.5012);
  EXPECT_DOUBLE_EQ(ours["texture"]["SE"].get<double>(), 0.0204);  // se_pooled, not the mean SE
  EXPECT_EQ(ours["texture"]["run"], fx.runs + "/ours-texture");
  EXPECT_EQ(ours["texture"]["test_meshes"], 2);
  EXPECT_DOUBLE_EQ(ours["geometry"]["CC"].get<double>(), 0.61);
  EXPECT_TRUE(j["rows"][2]["stages"]["texture"].is_null());
  EXPECT_TRUE(j["rows"][3]["stages"]["geometry"].is_null());
  EXPECT_DOUBLE_EQ(j["rows"][3]["stages"]["color"]["SE"].get<double>(), 0.066);
  EXPECT_DOUBLE_EQ(j["best"]["geometry"]["KLD"]["value"].get<double>(), 0.65);
  EXPECT_EQ(j["best"]["geometry"]["KLD"]["models"], nlohmann::json({"meshnet"}));
  EXPECT_EQ(j["best"]["geometry"]["CC"]["models"], nlohmann::json({"texmeshnet"}));
  EXPECT_DOUBLE_EQ(j["best"]["texture"]["SIM"]["value"].get<double>(), 0.6004);
  EXPECT_EQ(j["best"]["texture"]["SIM"]["models"], nlohmann::json({"texmeshnet", "pointnet"}));
  EXPECT_EQ(j["best"]["color"]["CC"]["models"], nlohmann::json({"my-model"}));
  // The same table as through the parent folder.
  const test::RunResult p = test::run_texsal("table " + q(fx.runs) + " -o " + q(fx.dir + "/p"));
  ASSERT_EQ(p.exit_code, 0) << p.err;
  EXPECT_EQ(test::read_text(fx.dir + "/p.md"), test::read_text(out + ".md"));
}

TEST(TableCli, IncompleteRunIsOneLineOrAWarningWithSkipIncomplete) {
  const Fixture fx;
  // A run still training: no results.json yet.
  test::write_text(fx.runs + "/pointnet-geometry/metrics.jsonl", "{\"epoch\": 1}\n");
  const test::RunResult r = test::run_texsal("table " + q(fx.runs) + " -o " + q(fx.dir + "/a"));
  expect_one_line_failure(r, fx.runs + "/pointnet-geometry: no results.json");
  EXPECT_NE(r.err.find("--skip-incomplete"), std::string::npos) << r.err;
  EXPECT_FALSE(test::file_exists(fx.dir + "/a.md"));
  EXPECT_FALSE(test::file_exists(fx.dir + "/a.json"));
  // Named directly, an empty folder is not a run either.
  const std::string empty = fx.dir + "/empty";
  fs::create_directories(empty);
  expect_one_line_failure(test::run_texsal("table " + q(fx.runs + "/ours-texture") + " " +
                                           q(empty) + " -o " + q(fx.dir + "/b")),
                          empty + ": no results.json");
  // A results.json without test results (a run without test meshes).
  nlohmann::json j = nlohmann::json::parse(test::read_text(fx.runs + "/ours-texture/results.json"));
  j.erase("test");
  test::write_text(fx.dir + "/notest/results.json", j.dump());
  expect_one_line_failure(
      test::run_texsal("table " + q(fx.dir + "/notest") + " -o " + q(fx.dir + "/c")),
      fx.dir + "/notest/results.json: no \"test\" entry");
  // --skip-incomplete: warnings naming both, and the table of the rest.
  const test::RunResult s = test::run_texsal("table " + q(fx.runs) + " " + q(fx.dir + "/notest") +
                                             " --skip-incomplete -o " + q(fx.dir + "/d"));
  ASSERT_EQ(s.exit_code, 0) << s.err;
  EXPECT_EQ(count_lines(s.err), 2) << s.err;
  EXPECT_NE(s.err.find("texsal: warning: " + fx.runs + "/pointnet-geometry: no results.json"),
            std::string::npos)
      << s.err;
  EXPECT_NE(s.err.find(fx.dir + "/notest/results.json: no \"test\" entry"), std::string::npos)
      << s.err;
  const nlohmann::json t = nlohmann::json::parse(test::read_text(fx.dir + "/d.json"));
  ASSERT_EQ(t["rows"].size(), 4u);
  EXPECT_TRUE(t["rows"][1]["stages"]["geometry"].is_null());  // pointnet geometry left out
  // Broken JSON is an error even with --skip-incomplete.
  test::write_text(fx.dir + "/broken/results.json", "{\"test\": ");
  expect_one_line_failure(test::run_texsal("table " + q(fx.dir + "/broken") +
                                           " --skip-incomplete -o " + q(fx.dir + "/e")),
                          fx.dir + "/broken/results.json: not valid JSON");
}

TEST(TableCli, TwoRunsOfOneModelAndStageNameBothFoldersOrPickLast) {
  const Fixture fx;
  const std::string again = fx.dir + "/more/pointnet-texture-2";
  write_run(again, {"pointnet", "texture", Where::kNetwork, 0.45, 0.5, 0.8, 0.045, constant},
            fx.items);
  const test::RunResult r = test::run_texsal("table " + q(fx.runs) + " " + q(fx.dir + "/more") +
                                             " -o " + q(fx.dir + "/a"));
  expect_one_line_failure(r, fx.runs + "/pointnet-texture ('pointnet texture') and " + again +
                                 " ('pointnet texture'): two runs of pointnet at the texture "
                                 "stage");
  EXPECT_NE(r.err.find("--pick last"), std::string::npos) << r.err;
  EXPECT_FALSE(test::file_exists(fx.dir + "/a.md"));
  // A run named twice (itself and through its folder) is one run, not a duplicate.
  const test::RunResult once = test::run_texsal(
      "table " + q(fx.runs) + " " + q(fx.runs + "/pointnet-texture") + " -o " + q(fx.dir + "/b"));
  EXPECT_EQ(once.exit_code, 0) << once.err;
  // --pick last: the later argument's run, with a warning naming the one left out.
  const test::RunResult p = test::run_texsal("table " + q(fx.runs) + " " + q(fx.dir + "/more") +
                                             " --pick last -o " + q(fx.dir + "/c"));
  ASSERT_EQ(p.exit_code, 0) << p.err;
  EXPECT_NE(p.err.find(fx.runs + "/pointnet-texture: left out"), std::string::npos) << p.err;
  const nlohmann::json j = nlohmann::json::parse(test::read_text(fx.dir + "/c.json"));
  EXPECT_EQ(j["rows"][1]["stages"]["texture"]["run"], again);
  EXPECT_DOUBLE_EQ(j["rows"][1]["stages"]["texture"]["CC"].get<double>(), 0.45);
  const test::RunResult bad = test::run_texsal("table " + q(fx.runs) + " --pick first");
  expect_one_line_failure(bad, "--pick first: use error or last");
}

TEST(TableCli, FigureHasOneColumnPerModelAndColumnsDifferWhereTheMapsDiffer) {
  const Fixture fx;
  const std::string out = fx.dir + "/fig";
  constexpr int kCell = 96;
  const test::RunResult r = test::run_texsal("table " + q(fx.runs) + " --figure --cell " +
                                             std::to_string(kCell) + " -o " + q(out));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Image png = load_image(out + ".png");
  // Texture stage (the default): ground truth, Ours, PointNet; both test meshes, one row each.
  // Layout of docs/table.md: margins 12, header 24, a 16-pixel name strip per row, footer 24.
  constexpr int kCols = 3, kRows = 2;
  ASSERT_EQ(png.width, 12 + kCols * (kCell + 12));
  ASSERT_EQ(png.height, 12 + 24 + kRows * (16 + kCell + 12) + 24);
  ASSERT_EQ(png.channels, 3);
  const nlohmann::json j = nlohmann::json::parse(test::read_text(out + ".json"));
  EXPECT_EQ(j["figure"]["stage"], "texture");
  EXPECT_EQ(j["figure"]["meshes"], nlohmann::json({"spot", "duck"}));
  auto cell = [&](int col, int row) {
    std::vector<uint8_t> px;
    const int x0 = 12 + col * (kCell + 12), y0 = 12 + 24 + row * (16 + kCell + 12) + 16;
    for (int y = y0; y < y0 + kCell; ++y)
      for (int x = x0; x < x0 + kCell; ++x)
        px.insert(px.end(), png.pixel(x, y), png.pixel(x, y) + 3);
    return px;
  };
  auto differing = [](const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
    int n = 0;
    for (size_t i = 0; i < a.size(); i += 3)
      n += std::abs(a[i] - b[i]) + std::abs(a[i + 1] - b[i + 1]) + std::abs(a[i + 2] - b[i + 2]) >
           30;
    return n;
  };
  auto drawn = [](const std::vector<uint8_t>& a) {
    int n = 0;
    for (size_t i = 0; i < a.size(); i += 3)
      n += !(a[i] == 255 && a[i + 1] == 255 && a[i + 2] == 255);
    return n;
  };
  for (int row = 0; row < kRows; ++row) {
    const auto gt = cell(0, row), ours = cell(1, row), flat = cell(2, row);
    EXPECT_GT(drawn(gt), kCell * kCell / 10) << row;  // the mesh is drawn, not blank
    // Ours is 3 gt + 1: normalised by its min/max it is the ground truth, pixel for pixel.
    EXPECT_EQ(differing(gt, ours), 0) << row;
    // PointNet's constant map is one colour (only the shading varies): most mesh pixels differ.
    EXPECT_GT(differing(gt, flat), drawn(gt) / 3) << row;
    EXPECT_EQ(drawn(gt), drawn(flat)) << row;  // one view of one mesh
  }
  EXPECT_GT(differing(cell(0, 0), cell(0, 1)), 0);  // two meshes
  // --figure-stage geometry: ground truth, Ours, MeshNet (1 - gt^2 differs from the gt).
  const test::RunResult g = test::run_texsal("table " + q(fx.runs) +
                                             " --figure --figure-stage geometry --meshes 1 "
                                             "--cell " +
                                             std::to_string(kCell) + " -o " + q(fx.dir + "/geo"));
  ASSERT_EQ(g.exit_code, 0) << g.err;
  const Image geo = load_image(fx.dir + "/geo.png");
  EXPECT_EQ(geo.width, 12 + 3 * (kCell + 12));
  EXPECT_EQ(geo.height, 12 + 24 + 1 * (16 + kCell + 12) + 24);
  // A stage without runs, and a prediction file missing.
  expect_one_line_failure(test::run_texsal("table " + q(fx.runs + "/ours-texture") +
                                           " --figure --figure-stage color -o " + q(fx.dir + "/x")),
                          "--figure-stage color: no run at this stage");
  fs::remove(fx.runs + "/pointnet-texture/test_predictions/duck.csv");
  expect_one_line_failure(
      test::run_texsal("table " + q(fx.runs) + " --figure --cell 32 -o " + q(fx.dir + "/y")),
      "pointnet-texture/test_predictions/duck.csv");
  EXPECT_FALSE(test::file_exists(fx.dir + "/y.md"));
}

TEST(TableCli, DifferentTestMeshesWarnAndAStageOutsideTheThreeIsAnError) {
  const Fixture fx;
  // A run tested on the first mesh only: a warning naming both runs, and the table as it is.
  write_run(fx.dir + "/short/pointnet-geometry",
            {"pointnet", "geometry", Where::kTop, 0.5, 0.5, 0.5, 0.05, constant}, {fx.items[0]});
  const test::RunResult r = test::run_texsal("table " + q(fx.runs) + " " + q(fx.dir + "/short") +
                                             " -o " + q(fx.dir + "/a"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(
      r.err.find(fx.dir + "/short/pointnet-geometry were tested on different meshes (2 and 1)"),
      std::string::npos)
      << r.err;
  const nlohmann::json j = nlohmann::json::parse(test::read_text(fx.dir + "/a.json"));
  EXPECT_EQ(j["rows"][1]["stages"]["geometry"]["test_meshes"], 1);
  EXPECT_TRUE(test::run_texsal("table " + q(fx.runs) + " " + q(fx.dir + "/short") + " -q -o " +
                               q(fx.dir + "/b"))
                  .err.empty());
  // A file without "se_pooled" (older texsal) shows the mean per-mesh SE.
  nlohmann::json old = nlohmann::json::parse(test::read_text(fx.runs + "/mine-color/results.json"));
  old["test"]["mean"].erase("se_pooled");
  test::write_text(fx.dir + "/old/results.json", old.dump());
  const test::RunResult o =
      test::run_texsal("table " + q(fx.dir + "/old") + " -o " + q(fx.dir + "/c"));
  ASSERT_EQ(o.exit_code, 0) << o.err;
  EXPECT_NE(test::read_text(fx.dir + "/c.md").find("| **0.999** |"), std::string::npos);
  // A stage texsal train does not write.
  nlohmann::json bad = old;
  bad["stage"] = "normals";
  test::write_text(fx.dir + "/bad/results.json", bad.dump());
  expect_one_line_failure(
      test::run_texsal("table " + q(fx.dir + "/bad") + " -o " + q(fx.dir + "/d")),
      fx.dir + "/bad/results.json: stage 'normals': expected geometry, color or texture");
}

TEST(TableCli, HelpListsEveryFlag) {
  const test::RunResult r = test::run_texsal("table --help");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* flag : {"-o,--output", "--pick", "--skip-incomplete", "--figure",
                           "--figure-stage", "--meshes", "--cell", "-q,--quiet"})
    EXPECT_NE(r.out.find(flag), std::string::npos) << flag << "\n" << r.out;
  const test::RunResult top = test::run_texsal("--help");
  EXPECT_NE(top.out.find("table"), std::string::npos) << top.out;
}

}  // namespace
}  // namespace texsal
