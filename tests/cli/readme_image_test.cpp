// The README's picture is what its command draws: the render command printed under the image in
// README.md, run on the first command's prediction for the bundled sample, gives
// docs/images/spot_saliency.png (pixel for pixel, within rounding).
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "support/test_helpers.h"
#include "texsal/mesh/image.h"

namespace texsal {
namespace {

// Shell-like words: spaces separate, double quotes group.
std::vector<std::string> words(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false, any = false;
  for (const char c : line) {
    if (c == '"') {
      quoted = !quoted;
      any = true;
    } else if (c == ' ' && !quoted) {
      if (any) out.push_back(cur);
      cur.clear();
      any = false;
    } else {
      cur += c;
      any = true;
    }
  }
  if (any) out.push_back(cur);
  return out;
}

TEST(ReadmeImage, IsTheOutputOfItsCommand) {
  const std::string src = TEXSAL_SOURCE_DIR;
  const std::string readme = test::read_text(src + "/README.md");
  const std::string image = "docs/images/spot_saliency.png";
  ASSERT_NE(readme.find("](" + image + ")"), std::string::npos) << "README shows " << image;
  const size_t at = readme.find("`build/texsal render ");
  ASSERT_NE(at, std::string::npos) << "README gives the render command of its picture";
  const std::string command = readme.substr(at + 1, readme.find('`', at + 1) - at - 1);
  std::vector<std::string> args = words(command);
  ASSERT_GE(args.size(), 4u);
  EXPECT_EQ(args.back(), image);
  EXPECT_NE(command.find("--values out/spot_saliency.csv"), std::string::npos) << command;

  // The first command's prediction, then the picture's command with its paths moved here.
  const std::string dir = test::temp_dir("readme_image");
  const test::RunResult p =
      test::run_texsal("predict '" + src + "/data/samples/spot/spot_textured.obj' -o '" + dir +
                       "/spot_saliency.csv'");
  ASSERT_EQ(p.exit_code, 0) << p.err;
  std::string line;
  for (size_t i = 1; i < args.size(); ++i) {
    std::string a = args[i];
    if (a == "out/spot_saliency.csv")
      a = dir + "/spot_saliency.csv";
    else if (a == image)
      a = dir + "/picture.png";
    else if (a.rfind("data/", 0) == 0)
      a = src + "/" + a;
    line += " '" + a + "'";
  }
  const test::RunResult r = test::run_texsal(line);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Image made = load_image(dir + "/picture.png");
  const Image shipped = load_image(src + "/" + image);
  ASSERT_EQ(made.width, shipped.width);
  ASSERT_EQ(made.height, shipped.height);
  ASSERT_EQ(made.channels, shipped.channels);
  long off = 0;
  for (size_t i = 0; i < made.pixels.size(); ++i)
    off += std::abs(made.pixels[i] - shipped.pixels[i]) > 2;
  EXPECT_LE(off, static_cast<long>(made.pixels.size() / 1000))
      << "regenerate it: " << command << " (after the README's first command)";
}

}  // namespace
}  // namespace texsal
