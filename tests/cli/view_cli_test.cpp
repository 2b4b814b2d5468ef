// texsal view and texsal render --fixations through the command line: the page is written with
// every map, the stimulus's turntable and the fixations; bad input is one line with no file left
// behind; a mesh without UVs falls back to shading with a warning. (The page in a real browser:
// web/test/viewer.test.mjs.)
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "cli/map_test_util.h"
#include "support/test_helpers.h"
#include "texsal/mesh/image.h"
#include "texsal/saliency/face_values.h"

namespace fs = std::filesystem;

namespace texsal {
namespace {

using test::ramp;
using test::spot;

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Spot with its texture coordinates taken out ("f a/t/n" -> "f a//n", no vt lines).
std::string spot_without_uvs(const std::string& dir) {
  std::ifstream in(spot());
  std::ofstream out(dir + "/spot_no_uv.obj");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("vt ", 0) == 0 || line.rfind("mtllib", 0) == 0 || line.rfind("usemtl", 0) == 0)
      continue;
    if (line.rfind("f ", 0) == 0) {
      std::string f = "f";
      std::istringstream corners(line.substr(2));
      for (std::string c; corners >> c;) f += " " + c.substr(0, c.find('/'));
      line = f;
    }
    out << line << "\n";
  }
  return dir + "/spot_no_uv.obj";
}

// Three fixations in the layout texsal gaze writes; the second on face 5855 (spot's last).
std::string fixations(const std::string& dir, int face = 5855) {
  return test::write_text(dir + "/fixations.csv",
                          "participant,start_s,end_s,duration_s,face,b0,b1,b2,x,y,z,u,v\n"
                          "p1,0.1,0.4,0.3,100,0.333333,0.333333,0.333334,0,0,0,0,0\n"
                          "p1,0.5,1.5,1.0," +
                              std::to_string(face) +
                              ",1,0,0,0,0,0,0,0\n"
                              "p2,0.2,0.3,0.1,2000,0.5,0.5,0,0,0,0,0,0\n"
                              "p2,0.4,0.6,0.2,-1,0,0,0,0,0,0,0,0\n");  // off the mesh: left out
}

TEST(ViewCli, WritesOnePageWithEveryMapTheTurntableAndTheFixations) {
  const std::string dir = test::temp_dir("view_cli");
  const std::string stimulus = test::write_text(
      dir + "/stimulus.json", "{\"mesh\": \"" + spot() +
                                  "\", \"center\": [0, 1.3, 0], \"radius_m\": 0.35, "
                                  "\"rotation\": {\"axis\": [0, 0, 1], \"deg_per_s\": 20}}");
  const std::string out = dir + "/page.html";
  const test::RunResult r = test::run_texsal(
      "view '" + spot() + "' --values '" + ramp(dir) + "' --label 'GROUND TRUTH' --values '" +
      ramp(dir) + "' --label PREDICTION --stimulus '" + stimulus + "' --fixations '" +
      fixations(dir) + "' --mode blend -o '" + out + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("5856 faces, 2 maps"), std::string::npos) << r.out;
  const std::string html = read_all(out);
  EXPECT_NE(html.find("\"label\":\"GROUND TRUTH\""), std::string::npos);
  EXPECT_NE(html.find("\"label\":\"PREDICTION\""), std::string::npos);
  EXPECT_NE(html.find("\"axis\":[0.0,0.0,1.0],\"deg_per_s\":20.0"), std::string::npos);
  EXPECT_NE(html.find("\"mode\":\"blend\""), std::string::npos);
  EXPECT_NE(html.find("<title>spot_textured.obj"), std::string::npos);
  EXPECT_NE(html.find("Turntable (20°/s)"), std::string::npos);
}

TEST(ViewCli, BadInputIsOneLineAndLeavesNoFile) {
  const std::string dir = test::temp_dir("view_cli_bad");
  const std::string short_csv = test::write_text(dir + "/short.csv", "0.5\n0.25\n");
  const std::string out = dir + "/out.html";
  test::expect_one_line_failures(
      "view", out,
      {
          {"--values '" + short_csv + "'", "short.csv"},
          {"--values '" + ramp(dir) + "' --colormap jet", "jet"},
          {"--mode heat", "needs at least one --values map"},
          {"--mode wireframe --values '" + ramp(dir) + "'", "use heat, blend or textured"},
          {"--fixations '" + fixations(dir, 5856) + "'", "line 3: face 5856 but the mesh has 5856"},
          {"--fixations '" + short_csv + "'", "no 'duration_s' column"},
          {"--label a --label b --values '" + ramp(dir) + "'", "give one label per map"},
      });
  const test::RunResult ext = test::run_texsal("view '" + spot() + "' -o '" + dir + "/x.png'");
  EXPECT_EQ(ext.exit_code, 1);
  EXPECT_NE(ext.err.find("writes .html"), std::string::npos) << ext.err;
  // An output folder that cannot be written.
  const std::string blocked = test::write_text(dir + "/file", "x");
  const test::RunResult r =
      test::run_texsal("view '" + spot() + "' -o '" + blocked + "/sub/o.html'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find(blocked), std::string::npos) << r.err;
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
}

TEST(ViewCli, AMeshWithoutUvsFallsBackToShadingWithAWarning) {
  const std::string dir = test::temp_dir("view_cli_nouv");
  const std::string mesh = spot_without_uvs(dir);
  const test::RunResult v = test::run_texsal("view '" + mesh + "' --values '" + ramp(dir) +
                                             "' --mode textured -o '" + dir + "/p.html'");
  ASSERT_EQ(v.exit_code, 0) << v.err;
  EXPECT_NE(v.err.find("has no texture coordinates"), std::string::npos) << v.err;
  const std::string page = read_all(dir + "/p.html");
  const size_t meta = page.find("id=\"texsal-meta\">");
  ASSERT_NE(meta, std::string::npos);
  const std::string json = page.substr(meta, page.find("</script>", meta) - meta);
  EXPECT_EQ(json.find("\"uv\":"), std::string::npos);             // no UVs sent
  EXPECT_NE(json.find("\"label\":\"ramp\""), std::string::npos);  // unlabelled: the file's stem
  const test::RunResult r =
      test::run_texsal("render '" + mesh + "' --size 64x64 -o '" + dir + "/p.png'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("has no texture coordinates"), std::string::npos) << r.err;
  EXPECT_EQ(load_image(dir + "/p.png").width, 64);
}

TEST(RenderCli, FixationsAreDotsSizedByDuration) {
  const std::string dir = test::temp_dir("render_cli_fix");
  const std::string plain = dir + "/plain.png", dots = dir + "/dots.png";
  // Four views, so that every fixation faces the camera in one of them.
  const std::string base = "render '" + spot() + "' --size 150x150 --views 4 ";
  ASSERT_EQ(test::run_texsal(base + "-o '" + plain + "'").exit_code, 0);
  const test::RunResult r =
      test::run_texsal(base + "--fixations '" + fixations(dir) + "' -o '" + dots + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Image a = load_image(plain), b = load_image(dots);
  ASSERT_EQ(a.width, b.width);
  // The dots change only few pixels, and those they change are dark (the disc) or white (its
  // ring).
  int changed = 0, dark = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      const uint8_t* p = a.pixel(x, y);
      const uint8_t* q = b.pixel(x, y);
      if (p[0] == q[0] && p[1] == q[1] && p[2] == q[2]) continue;
      ++changed;
      dark += q[0] < 60 && q[1] < 60 && q[2] < 60;
    }
  EXPECT_GT(changed, 10);
  EXPECT_LT(changed, a.width * a.height / 50);
  EXPECT_GT(dark, 4);
}

}  // namespace
}  // namespace texsal
