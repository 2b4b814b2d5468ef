// What the render and view command tests share: Spot from the corpus and a ramp map over its
// faces.
#pragma once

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

}  // namespace texsal::test
