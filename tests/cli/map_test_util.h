// What the render and view command tests share: Spot from the corpus, a ramp map over its faces,
// and the bad-input check.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "support/test_helpers.h"
#include "texsal/saliency/face_values.h"

namespace texsal::test {

inline std::string spot() {
  return corpus_mesh("keenan-crane/spot/spot_textured.obj");
}

/// DIR/ramp.csv: face f of Spot's 5,856 gets f / 5856.
inline std::string ramp(const std::string& dir) {
  std::vector<float> v(5856);
  for (size_t f = 0; f < v.size(); ++f) v[f] = static_cast<float>(f) / v.size();
  write_face_values(dir + "/ramp.csv", v);
  return dir + "/ramp.csv";
}

struct BadArgs {
  std::string args;     ///< after "texsal COMMAND SPOT"
  std::string message;  ///< what the error line must contain
};

/// Runs "texsal COMMAND SPOT ARGS -o OUT" for each case: exit code 1, one line on stderr that
/// contains the case's message, and no OUT left behind.
inline void expect_one_line_failures(const std::string& command, const std::string& out,
                                     const std::vector<BadArgs>& cases) {
  for (const BadArgs& c : cases) {
    SCOPED_TRACE(c.args);
    const RunResult r = run_texsal(command + " '" + spot() + "' " + c.args + " -o '" + out + "'");
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(std::filesystem::exists(out));
  }
}

}  // namespace texsal::test
