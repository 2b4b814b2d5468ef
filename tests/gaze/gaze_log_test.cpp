// Gaze log and stimulus IO: columns by name, validation messages with file:line, pose over time.
#include "texsal/gaze/gaze_log.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdlib>

#include "gaze_test_util.h"
#include "support/test_helpers.h"
#include "texsal/gaze/stimulus.h"
#include "texsal/mesh/error.h"

namespace texsal {
namespace {

std::string error_of(const std::string& path) {
  try {
    read_gaze_log(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

std::string good_rows() {
  return test::log_row(0.0, {0, 1.6, 2}, {0, 0, -2}, 1) +
         test::log_row(0.01, {0, 1.6, 2}, {0, 0, -1}, 0) +
         test::log_row(0.02, {0, 1.6, 2}, {1, 0, 0}, 1);
}

TEST(GazeLog, ReadsColumnsByNameIgnoresExtrasAndNormalisesDirections) {
  const std::string dir = test::temp_dir("gazelog");
  // Columns reordered, one extra column, spaces and CRLF.
  const std::string text =
      "valid, extra, time_s,gaze_dir_x,gaze_dir_y,gaze_dir_z,gaze_origin_x,gaze_origin_y,"
      "gaze_origin_z,head_pos_x,head_pos_y,head_pos_z,head_dir_x,head_dir_y,head_dir_z\r\n"
      "1, foo, 0.5, 0, 0, -4, 0.1, 1.6, 2, 0, 1.7, 2, 0, 0, -1\r\n"
      "0, bar, 0.6, nan, nan, nan, nan, nan, nan, 0, 1.7, 2, 0, 0, -1\r\n";
  const GazeLog log = read_gaze_log(test::write_text(dir + "/p.csv", text));
  ASSERT_EQ(log.samples.size(), 2u);
  EXPECT_EQ(log.num_valid(), 1);
  EXPECT_DOUBLE_EQ(log.samples[0].time_s, 0.5);
  EXPECT_NEAR(log.samples[0].gaze_dir.z(), -1.0, 1e-12);  // normalised from length 4
  EXPECT_DOUBLE_EQ(log.samples[0].gaze_origin.x(), 0.1);
  EXPECT_DOUBLE_EQ(log.samples[0].head_pos.y(), 1.7);
  EXPECT_FALSE(log.samples[1].valid);
  EXPECT_EQ(log.samples[1].line, 3);
}

TEST(GazeLog, NumbersParseAsStrtodWouldAndTheLastLineNeedsNoNewline) {
  // std::from_chars first, strtod for what it leaves (a leading '+', hexadecimal); exponents,
  // padding and no final newline.
  const std::string dir = test::temp_dir("gazelog");
  const std::string text = test::log_header() +
                           "+0.5,1e-1,1.6E0,2,0,0,-4,0,1.7,2,0,0,-1,1\n"
                           "0x1p0, 0.25 ,1.6,2,0,0,-1,0,1.7,2,0,0,-1,+1\n"
                           "1.0000000000000002,0,1.6,2,-0,0,-1,0,1.7,2,0,0,-1,0";
  const GazeLog log = read_gaze_log(test::write_text(dir + "/p.csv", text));
  ASSERT_EQ(log.samples.size(), 3u);
  EXPECT_EQ(log.samples[0].time_s, 0.5);
  EXPECT_EQ(log.samples[0].gaze_origin.x(), 0.1);
  EXPECT_EQ(log.samples[0].gaze_origin.y(), 1.6);
  EXPECT_EQ(log.samples[1].time_s, 1.0);
  EXPECT_EQ(log.samples[1].gaze_origin.x(), 0.25);
  EXPECT_TRUE(log.samples[1].valid);
  EXPECT_EQ(log.samples[2].time_s, std::strtod("1.0000000000000002", nullptr));
  EXPECT_FALSE(log.samples[2].valid);
  EXPECT_EQ(log.samples[2].line, 4);
  // A field with trailing garbage is still an error.
  const std::string msg = error_of(test::write_text(
      dir + "/junk.csv", test::log_header() + "0.0,0,1.6,2x,0,0,-1,0,1.6,2,0,0,-1,1\n"));
  EXPECT_NE(msg.find("junk.csv:2: column 'gaze_origin_z' has '2x'"), std::string::npos) << msg;
}

TEST(GazeLog, WriteThenReadRoundTrips) {
  const std::string dir = test::temp_dir("gazelog");
  const GazeLog a =
      read_gaze_log(test::write_text(dir + "/a.csv", test::log_header() + good_rows()));
  write_gaze_log(dir + "/b.csv", a);
  const GazeLog b = read_gaze_log(dir + "/b.csv");
  ASSERT_EQ(b.samples.size(), 3u);
  EXPECT_NEAR(b.samples[2].gaze_dir.x(), 1.0, 1e-7);
  EXPECT_NEAR(b.samples[1].time_s, 0.01, 1e-9);
  EXPECT_FALSE(b.samples[1].valid);
}

TEST(GazeLog, MissingColumnNamesFileLineAndColumn) {
  const std::string dir = test::temp_dir("gazelog");
  std::string header = test::log_header();
  header.replace(header.find(",gaze_dir_z"), 11, "");
  const std::string msg = error_of(test::write_text(dir + "/p.csv", header + "1,2\n"));
  EXPECT_NE(msg.find(dir + "/p.csv:1: missing column 'gaze_dir_z'"), std::string::npos) << msg;
}

TEST(GazeLog, DuplicateAndUnsortedTimestampsNameTheLine) {
  const std::string dir = test::temp_dir("gazelog");
  const std::string dup =
      test::log_header() + good_rows() + test::log_row(0.02, {0, 1.6, 2}, {0, 0, -1}, 1);
  std::string msg = error_of(test::write_text(dir + "/dup.csv", dup));
  EXPECT_NE(msg.find("dup.csv:5:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("duplicate timestamp"), std::string::npos) << msg;
  const std::string uns =
      test::log_header() + good_rows() + test::log_row(0.015, {0, 1.6, 2}, {0, 0, -1}, 1);
  msg = error_of(test::write_text(dir + "/uns.csv", uns));
  EXPECT_NE(msg.find("uns.csv:5:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("unsorted"), std::string::npos) << msg;
}

TEST(GazeLog, NanDirectionOnAValidSampleIsAnError) {
  const std::string dir = test::temp_dir("gazelog");
  const std::string text = test::log_header() + test::log_row(0.0, {0, 1.6, 2}, {0, 0, -1}, 1) +
                           "0.01,0,1.6,2,nan,0,-1,0,1.6,2,0,0,-1,1\n";
  const std::string msg = error_of(test::write_text(dir + "/nan.csv", text));
  EXPECT_NE(msg.find("nan.csv:3:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("non-finite"), std::string::npos) << msg;
}

TEST(GazeLog, NoValidSamplesAndBadFieldsAreErrors) {
  const std::string dir = test::temp_dir("gazelog");
  std::string msg = error_of(test::write_text(
      dir + "/none.csv", test::log_header() + test::log_row(0.0, {0, 1.6, 2}, {0, 0, -1}, 0) +
                             test::log_row(0.1, {0, 1.6, 2}, {0, 0, -1}, 0)));
  EXPECT_NE(msg.find("none.csv:2: no valid samples in 2 rows"), std::string::npos) << msg;
  msg = error_of(test::write_text(dir + "/short.csv", test::log_header() + "0.0,1,2,3\n"));
  EXPECT_NE(msg.find("short.csv:2: 4 fields"), std::string::npos) << msg;
  msg = error_of(test::write_text(dir + "/word.csv",
                                  test::log_header() + "0.0,0,1.6,abc,0,0,-1,0,1.6,2,0,0,-1,1\n"));
  EXPECT_NE(msg.find("word.csv:2: column 'gaze_origin_z' has 'abc'"), std::string::npos) << msg;
  msg = error_of(test::write_text(dir + "/valid.csv",
                                  test::log_header() + "0.0,0,1.6,2,0,0,-1,0,1.6,2,0,0,-1,2\n"));
  EXPECT_NE(msg.find("valid.csv:2: valid is '2'"), std::string::npos) << msg;
  msg = error_of(test::write_text(dir + "/empty.csv", ""));
  EXPECT_NE(msg.find("empty.csv:1: empty or missing header"), std::string::npos) << msg;
}

TEST(Stimulus, ReadsResolvesTheMeshAndGivesThePoseOverTime) {
  const std::string dir = test::temp_dir("stimulus");
  test::write_text(dir + "/m/ball.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  const std::string path =
      test::write_text(dir + "/s.json",
                       R"({"mesh": "m/ball.obj", "center": [0, 1.3, 0], "radius_m": 0.5,
          "rotation": {"axis": [0, 2, 0], "deg_per_s": -15, "start_deg": 0, "start_time_s": 0}})");
  const Stimulus s = read_stimulus(path);
  EXPECT_EQ(s.mesh_path, dir + "/m/ball.obj");
  EXPECT_NEAR(s.axis.y(), 1.0, 1e-12);  // normalised
  // After 6 s at -15 deg/s the turntable has turned -90 deg about +y: local +x is world +z.
  const Pose p = pose_at(s, 6.0);
  const Eigen::Vector3d w = p.to_world({1, 0, 0});
  EXPECT_NEAR(w.x(), 0.0, 1e-12);
  EXPECT_NEAR(w.y(), 1.3, 1e-12);
  EXPECT_NEAR(w.z(), 0.5, 1e-12);
  const Eigen::Vector3d back = p.to_local(w);
  EXPECT_NEAR((back - Eigen::Vector3d(1, 0, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((pose_at(s, 0.0).to_world({1, 0, 0}) - Eigen::Vector3d(0.5, 1.3, 0)).norm(), 0.0,
              1e-12);
}

TEST(Stimulus, MissingMeshAndBadKeysNameTheStimulusFile) {
  const std::string dir = test::temp_dir("stimulus");
  const std::string path = test::write_text(
      dir + "/s.json", R"({"mesh": "Apple.obj", "center": [0, 1.3, 0], "radius_m": 0.35})");
  try {
    read_stimulus(path);
    FAIL() << "expected an error";
  } catch (const IOError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path + ": mesh \"Apple.obj\" not found"), std::string::npos) << msg;
  }
  test::write_text(dir + "/Apple.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  const std::string bad = test::write_text(
      dir + "/b.json", R"({"mesh": "Apple.obj", "center": [0, 1.3], "radius_m": 0.35})");
  EXPECT_THROW(read_stimulus(bad), InvalidInputError);
  const std::string neg = test::write_text(
      dir + "/n.json", R"({"mesh": "Apple.obj", "center": [0, 1.3, 0], "radius_m": -1})");
  EXPECT_THROW(read_stimulus(neg), InvalidInputError);
  const std::string nojson = test::write_text(dir + "/j.json", "{ mesh: ");
  EXPECT_THROW(read_stimulus(nojson), InvalidInputError);
}

}  // namespace
}  // namespace texsal
