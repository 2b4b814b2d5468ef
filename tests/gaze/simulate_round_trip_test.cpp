// Round trip through the binary: `texsal simulate` from a known smooth attention map on a shared
// mesh, then `texsal gaze`; the recovered map must correlate with the attention map. Also the
// command-line error paths: one line naming the file and line, a non-zero exit, no output.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "support/test_helpers.h"
#include "texsal/gaze/gaze_maps.h"
#include "texsal/mesh/geometry.h"
#include "texsal/mesh/image.h"
#include "texsal/mesh/mesh_io.h"

namespace fs = std::filesystem;

namespace texsal {
namespace {

// Per-face CSV, one value per line (the gaze suite does not link the saliency module).
std::vector<float> read_face_values(const std::string& path, size_t expected) {
  std::vector<float> v;
  std::istringstream in(test::read_text(path));
  std::string line;
  while (std::getline(in, line))
    if (!line.empty()) v.push_back(std::stof(line));
  EXPECT_EQ(v.size(), expected) << path;
  return v;
}
void write_face_values(const std::string& path, const std::vector<float>& v) {
  std::string s;
  char buf[32];
  for (float x : v) {
    std::snprintf(buf, sizeof(buf), "%.6f\n", x);
    s += buf;
  }
  test::write_text(path, s);
}

const char* kSpot = "keenan-crane/spot/spot_textured.obj";

// Two Gaussian blobs (sigma 0.35 in the normalised frame) on a small floor: smooth, and both blobs
// on parts that the turntable shows to a standing observer.
std::vector<float> smooth_attention(const TexturedMesh& mesh) {
  const std::vector<float> local =
      apply_normalization(mesh.positions, network_normalization(mesh.positions));
  const FaceGeometry g = compute_face_geometry(local, mesh.faces);
  const int32_t nf = mesh.num_faces();
  auto c = [&](int32_t f) {
    return Eigen::Vector3f(g.centers[3 * f], g.centers[3 * f + 1], g.centers[3 * f + 2]);
  };
  int32_t f1 = 0, f2 = 0;
  for (int32_t f = 0; f < nf; ++f) {
    if (c(f).y() + c(f).x() > c(f1).y() + c(f1).x()) f1 = f;
    if (c(f).y() - c(f).x() > c(f2).y() - c(f2).x()) f2 = f;
  }
  std::vector<float> a(nf);
  for (int32_t f = 0; f < nf; ++f) {
    const float d1 = (c(f) - c(f1)).squaredNorm(), d2 = (c(f) - c(f2)).squaredNorm();
    a[f] = 0.05f + std::exp(-d1 / (2 * 0.35f * 0.35f)) + 0.7f * std::exp(-d2 / (2 * 0.35f * 0.35f));
  }
  return a;
}

TEST(SimulateRoundTrip, RecoveredMapCorrelatesWithTheAttentionMap) {
  const std::string mesh_path = test::corpus_mesh(kSpot);
  LoadOptions load;
  load.load_images = false;
  const TexturedMesh mesh = load_mesh(mesh_path, load);
  const std::vector<float> attention = smooth_attention(mesh);
  const std::string dir = test::temp_dir("roundtrip");
  write_face_values(dir + "/attention.csv", attention);
  const int kParticipants = 16;
  const test::RunResult sim = test::run_texsal(
      "simulate '" + mesh_path + "' --attention '" + dir + "/attention.csv' " + "--participants " +
      std::to_string(kParticipants) + " --seed 5 -o '" + dir + "/logs'");
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  ASSERT_TRUE(test::file_exists(dir + "/logs/stimulus.json"));
  ASSERT_TRUE(test::file_exists(dir + "/logs/participant_16.csv"));

  std::printf("  participants   CC(recovered, attention)\n");
  std::vector<double> ccs;
  for (int n : {1, 2, 4, 8, 16}) {
    std::string logs;
    for (int p = 1; p <= n; ++p) {
      char name[64];
      std::snprintf(name, sizeof(name), "/logs/participant_%02d.csv", p);
      logs += " '" + dir + name + "'";
    }
    const std::string out = dir + "/out" + std::to_string(n);
    const test::RunResult r = test::run_texsal("gaze -q --threads 2 --stimulus '" + dir +
                                               "/logs/stimulus.json'" + logs + " -o '" + out + "'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const std::vector<float> sal = read_face_values(out + "/saliency.csv", mesh.num_faces());
    const double cc = pearson_cc(sal, attention);
    ccs.push_back(cc);
    std::printf("  %12d   %.3f\n", n, cc);
    if (n == kParticipants) {
      const nlohmann::json rep = nlohmann::json::parse(test::read_text(out + "/report.json"));
      EXPECT_EQ(rep["participants"].size(), 16u);
      EXPECT_EQ(rep["totals"]["samples"].get<long>(), 16L * 24 * 120);
      EXPECT_GT(rep["totals"]["valid_ratio"].get<double>(), 0.9);  // blinks only
      EXPECT_LT(rep["totals"]["valid_ratio"].get<double>(), 0.995);
      EXPECT_GT(rep["totals"]["missed"].get<long>(), 0);  // look-aways
      EXPECT_GT(rep["totals"]["fixations"].get<long>(), 16 * 40);
      EXPECT_EQ(test::list_dir(out + "/participants").size(), 16u);
      const std::string fix = test::read_text(out + "/fixations.csv");
      EXPECT_EQ(fix.rfind("participant,start_s,end_s,duration_s,face,b0,b1,b2,x,y,z,u,v\n", 0), 0u);
      const std::vector<float> dwell =
          read_face_values(out + "/fixation_map.csv", mesh.num_faces());
      double total = 0;
      for (float d : dwell) total += d;
      EXPECT_GT(total, 16 * 24 * 0.5);  // most of each 24 s is spent fixating the mesh
      // The study's pictures: the page with both maps and every fixation, and the figure.
      const std::string page = test::read_text(out + "/view.html");
      EXPECT_NE(page.find("\"label\":\"dwell (s)\""), std::string::npos);
      EXPECT_NE(page.find("16 participants"), std::string::npos);
      const Image fig = load_image(out + "/saliency.png");
      EXPECT_EQ(fig.width, 3 * 360);
    }
  }
  EXPECT_GE(ccs.back(), 0.8);
  EXPECT_GT(ccs.back(), ccs.front());
}

TEST(SimulateRoundTrip, DatasetLayoutIsWrittenForTraining) {
  const std::string mesh_path = test::corpus_mesh(kSpot);
  const std::string dir = test::temp_dir("dataset");
  test::write_text(dir + "/ones.csv", [] {
    std::string s;
    for (int i = 0; i < 5856; ++i) s += "1\n";
    return s;
  }());
  ASSERT_EQ(test::run_texsal("simulate '" + mesh_path + "' --attention '" + dir +
                             "/ones.csv' --participants 2 --duration 6 -o '" + dir + "/logs'")
                .exit_code,
            0);
  const test::RunResult r =
      test::run_texsal("gaze -q --stimulus '" + dir + "/logs/stimulus.json' '" + dir +
                       "/logs/participant_01.csv' '" + dir +
                       "/logs/participant_02.csv' --dataset '" + dir + "/root' --condition Ours");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<float> sal =
      read_face_values(dir + "/root/SaliencyMap/Ours/spot_textured.csv", 5856);
  EXPECT_FLOAT_EQ(*std::max_element(sal.begin(), sal.end()), 1.f);
  EXPECT_EQ(read_face_values(dir + "/root/FixationMap/spot_textured.csv", 5856).size(), 5856u);
  EXPECT_TRUE(test::file_exists(dir + "/root/MeshFile/Ours/spot_textured/spot_textured.obj"));
  EXPECT_TRUE(test::file_exists(dir + "/root/GazeReport/Ours/spot_textured.json"));
}

// One error line on stderr (progress lines may precede it) that contains `what`, a non-zero exit,
// and no output folder or staging folder left behind.
void expect_clean_failure(const std::string& args, const std::string& out,
                          const std::string& what) {
  const test::RunResult r = test::run_texsal(args);
  EXPECT_NE(r.exit_code, 0) << args;
  const size_t at = r.err.find("texsal: error: ");
  ASSERT_NE(at, std::string::npos) << r.err;
  const std::string line = r.err.substr(at);
  EXPECT_NE(line.find(what), std::string::npos) << r.err;
  EXPECT_EQ(std::count(line.begin(), line.end(), '\n'), 1) << r.err;  // a single last line
  EXPECT_FALSE(fs::exists(out)) << out;
  for (const auto& e : fs::directory_iterator(fs::path(out).parent_path()))
    EXPECT_EQ(e.path().filename().string().find(".tmp-gaze"), std::string::npos) << e.path();
}

TEST(GazeCli, BadInputFailsWithFileAndLineAndWritesNothing) {
  const std::string dir = test::temp_dir("gazecli");
  const std::string mesh_path = test::corpus_mesh(kSpot);
  const std::string stim =
      test::write_text(dir + "/s.json", "{\"mesh\": \"" + mesh_path +
                                            "\", \"center\": [0, 1.3, 0], \"radius_m\": 0.35}");
  const std::string header =
      "time_s,gaze_origin_x,gaze_origin_y,gaze_origin_z,gaze_dir_x,gaze_dir_y,gaze_dir_z,"
      "head_pos_x,head_pos_y,head_pos_z,head_dir_x,head_dir_y,head_dir_z,valid\n";
  const std::string good =
      test::write_text(dir + "/good.csv", header +
                                              "0,0,1.3,2,0,0,-1,0,1.3,2,0,0,-1,1\n"
                                              "0.01,0,1.3,2,0,0,-1,0,1.3,2,0,0,-1,1\n");
  const std::string out = dir + "/out";
  const std::string unsorted = test::write_text(
      dir + "/unsorted.csv",
      header + "0.02,0,1.3,2,0,0,-1,0,1.3,2,0,0,-1,1\n0.01,0,1.3,2,0,0,-1,0,1.3,2,0,0,-1,1\n");
  expect_clean_failure(
      "gaze --stimulus '" + stim + "' '" + good + "' '" + unsorted + "' -o '" + out + "'", out,
      unsorted + ":3:");
  const std::string nan =
      test::write_text(dir + "/nan.csv", header + "0,0,1.3,2,nan,0,-1,0,1.3,2,0,0,-1,1\n");
  expect_clean_failure("gaze --stimulus '" + stim + "' '" + nan + "' -o '" + out + "'", out,
                       nan + ":2: a valid sample has a non-finite");
  // Logs are parsed in parallel, but errors come as a sequential read gives them: the first bad
  // file in argument order, and a repeated name only after the files before it.
  expect_clean_failure("gaze --stimulus '" + stim + "' '" + good + "' '" + nan + "' '" + unsorted +
                           "' -o '" + out + "'",
                       out, nan + ":2: a valid sample has a non-finite");
  expect_clean_failure(
      "gaze --stimulus '" + stim + "' '" + unsorted + "' '" + nan + "' -o '" + out + "'", out,
      unsorted + ":3:");
  fs::create_directories(dir + "/again");
  const std::string good_again = test::write_text(dir + "/again/good.csv", test::read_text(good));
  expect_clean_failure("gaze --stimulus '" + stim + "' '" + good + "' '" + good_again + "' '" +
                           nan + "' -o '" + out + "'",
                       out, good_again + ": participant name 'good'");
  expect_clean_failure("gaze --stimulus '" + stim + "' '" + nan + "' '" + good + "' '" +
                           good_again + "' -o '" + out + "'",
                       out, nan + ":2:");
  const std::string nocol = test::write_text(dir + "/nocol.csv", "time_s,valid\n0,1\n");
  expect_clean_failure("gaze --stimulus '" + stim + "' '" + nocol + "' -o '" + out + "'", out,
                       nocol + ":1: missing column 'gaze_origin_x'");
  const std::string invalid =
      test::write_text(dir + "/invalid.csv", header + "0,0,1.3,2,0,0,-1,0,1.3,2,0,0,-1,0\n");
  expect_clean_failure("gaze --stimulus '" + stim + "' '" + invalid + "' -o '" + out + "'", out,
                       invalid + ":2: no valid samples");
  const std::string missing = test::write_text(
      dir + "/missing.json", R"({"mesh": "Apple.obj", "center": [0, 1.3, 0], "radius_m": 0.35})");
  expect_clean_failure("gaze --stimulus '" + missing + "' '" + good + "' -o '" + out + "'", out,
                       missing + ": mesh \"Apple.obj\" not found");
  // A log that never looks at the mesh.
  const std::string away =
      test::write_text(dir + "/away.csv", header +
                                              "0,0,1.3,2,0,0,1,0,1.3,2,0,0,-1,1\n"
                                              "0.1,0,1.3,2,0,0,1,0,1.3,2,0,0,-1,1\n");
  expect_clean_failure("gaze --stimulus '" + stim + "' '" + away + "' -o '" + out + "'", out,
                       stim + ": no fixation sample");
  // simulate: an attention map with the wrong length names the CSV.
  const std::string bad_att = test::write_text(dir + "/att.csv", "1\n2\n");
  expect_clean_failure(
      "simulate '" + mesh_path + "' --attention '" + bad_att + "' -o '" + out + "'", out, bad_att);
}

TEST(GazeCli, AFailedRunLeavesAGoodOutputFolderUntouched) {
  const std::string dir = test::temp_dir("gazecli");
  const std::string mesh_path = test::corpus_mesh(kSpot);
  const std::string stim =
      test::write_text(dir + "/s.json", "{\"mesh\": \"" + mesh_path +
                                            "\", \"center\": [0, 1.3, 0], \"radius_m\": 0.35}");
  const std::string out = dir + "/out";
  test::write_text(out + "/saliency.csv", "previous\n");
  const std::string bad = test::write_text(dir + "/bad.csv", "time_s\n");
  const test::RunResult r =
      test::run_texsal("gaze --stimulus '" + stim + "' '" + bad + "' -o '" + out + "'");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(test::read_text(out + "/saliency.csv"), "previous\n");
  EXPECT_EQ(test::list_dir(out).size(), 1u);
}

}  // namespace
}  // namespace texsal
