#include "texsal/saliency/face_values.h"

#include <gtest/gtest.h>

#include "support/test_helpers.h"
#include "texsal/mesh/error.h"

namespace texsal {
namespace {

TEST(FaceValues, RoundTripSixDecimals) {
  const std::string dir = test::temp_dir("values");
  write_face_values(dir + "/a.csv", {0.f, 0.5f, 1.f / 3.f, 12.25f});
  EXPECT_EQ(test::read_text(dir + "/a.csv"), "0.000000\n0.500000\n0.333333\n12.250000\n");
  const std::vector<float> v = read_face_values(dir + "/a.csv", 4);
  ASSERT_EQ(v.size(), 4u);
  EXPECT_NEAR(v[2], 0.333333f, 1e-7f);
  EXPECT_TRUE(test::list_dir(dir) == std::vector<std::string>{"a.csv"});  // no temp file left
}

TEST(FaceValues, AcceptsCrlfTrailingNewlineAndFirstColumn) {
  const std::string dir = test::temp_dir("values");
  test::write_text(dir + "/b.csv", "1\r\n2.5,7\r\n-3e-1\r\n");
  const std::vector<float> v = read_face_values(dir + "/b.csv");
  ASSERT_EQ(v.size(), 3u);
  EXPECT_FLOAT_EQ(v[1], 2.5f);
  EXPECT_FLOAT_EQ(v[2], -0.3f);
}

void expect_error(const std::string& path, long count, const std::string& needle) {
  try {
    read_face_values(path, count);
    FAIL() << "expected an error for " << path;
  } catch (const InvalidInputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find(needle), std::string::npos) << msg;
  }
}

TEST(FaceValues, BadFilesNameFileAndLine) {
  const std::string dir = test::temp_dir("values");
  expect_error(test::write_text(dir + "/count.csv", "1\n2\n3\n"), 4,
               "3 values but the mesh has 4 faces");
  expect_error(test::write_text(dir + "/header.csv", "saliency\n1\n"), -1, ":1:");
  expect_error(test::write_text(dir + "/blank.csv", "1\n\n2\n"), -1, ":2: empty line");
  expect_error(test::write_text(dir + "/nan.csv", "1\nnan\n"), -1, ":2: non-finite");
  expect_error(test::write_text(dir + "/junk.csv", "1\n0.5x\n"), -1, ":2:");
  EXPECT_THROW(read_face_values(dir + "/missing.csv"), IOError);
}

}  // namespace
}  // namespace texsal
