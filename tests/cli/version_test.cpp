// `texsal --version` names the newest released version of CHANGELOG.md.
#include <gtest/gtest.h>

#include <regex>
#include <string>

#include "support/test_helpers.h"

namespace texsal {
namespace {

TEST(CliVersion, AgreesWithTheNewestReleaseInTheChangelog) {
  const std::string changelog = test::read_text(std::string(TEXSAL_SOURCE_DIR) + "/CHANGELOG.md");
  ASSERT_FALSE(changelog.empty()) << "CHANGELOG.md is missing";
  // Release headings read "## [X.Y.Z] - date"; "## [Unreleased]" is not one.
  std::smatch m;
  ASSERT_TRUE(std::regex_search(changelog, m, std::regex(R"(\n## \[(\d+\.\d+\.\d+)\])")))
      << "CHANGELOG.md has no release heading";
  const test::RunResult r = test::run_texsal("--version");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "texsal " + m[1].str() + "\n");
}

}  // namespace
}  // namespace texsal
