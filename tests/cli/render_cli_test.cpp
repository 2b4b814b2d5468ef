// texsal render through the command line: the figure's layout (rows of maps, columns of views,
// label and colour-bar strips), and bad input as one line with no file left behind.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "cli/map_test_util.h"
#include "support/test_helpers.h"
#include "texsal/mesh/image.h"
#include "texsal/mesh/mesh_io.h"
#include "texsal/saliency/face_values.h"

namespace fs = std::filesystem;

namespace texsal {
namespace {

using test::ramp;
using test::spot;

TEST(RenderCli, TwoMapsByThreeViewsMakeTheFigure) {
  const std::string dir = test::temp_dir("render_cli");
  const std::string csv = ramp(dir);
  const test::RunResult r = test::run_texsal(
      "render '" + spot() + "' --values '" + csv + "' --label 'GROUND TRUTH' --values '" + csv +
      "' --label PREDICTION --views 3 --size 200x160 --mode blend -o '" + dir + "/fig.png'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Image img = load_image(dir + "/fig.png");
  EXPECT_EQ(img.width, 3 * 200);
  // Per row: a label strip (9 x scale 2), the views, a colour-bar strip (14 x 2).
  EXPECT_EQ(img.height, 2 * (18 + 160 + 28));
  // The colour bar (half a view wide, centred) runs through turbo: blue on the left, red on the
  // right.
  const int bar_y = 18 + 160 + 4 + 2;
  const uint8_t* left = img.pixel(img.width / 2 - 45, bar_y);
  const uint8_t* right = img.pixel(img.width / 2 + 45, bar_y);
  EXPECT_GT(left[2], left[0]);
  EXPECT_GT(right[0], right[2]);
}

TEST(RenderCli, TexturedPictureOfAMeshWithoutMapsIsOneView) {
  const std::string dir = test::temp_dir("render_cli_tex");
  const test::RunResult r =
      test::run_texsal("render '" + spot() + "' --size 120x100 -o '" + dir + "/t.png'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Image img = load_image(dir + "/t.png");
  EXPECT_EQ(img.width, 120);
  EXPECT_EQ(img.height, 100);
}

TEST(RenderCli, BadInputIsOneLineAndLeavesNoFile) {
  const std::string dir = test::temp_dir("render_cli_bad");
  const std::string short_csv = test::write_text(dir + "/short.csv", "0.5\n0.25\n");
  const std::string out = dir + "/out.png";
  test::expect_one_line_failures("render", out,
                                 {
                                     {"--values '" + short_csv + "'", "short.csv"},
                                     {"--values '" + ramp(dir) + "' --colormap jet", "jet"},
                                     {"--mode heat", "needs at least one --values map"},
                                     {"--size 12", "WIDTHxHEIGHT"},
                                     {"--distance 0.5", "inside the mesh's bounding sphere"},
                                 });
  // An output folder that cannot be written.
  const std::string blocked = test::write_text(dir + "/file", "x");
  const test::RunResult r =
      test::run_texsal("render '" + spot() + "' -o '" + blocked + "/sub/out.png'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find(blocked), std::string::npos) << r.err;
}

}  // namespace
}  // namespace texsal
