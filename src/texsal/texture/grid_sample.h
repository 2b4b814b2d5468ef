// The texels and weights of one lookup of torch's grid_sample with align_corners=True and zero
// padding, the convention of the published network's patch sampling
// (docs/reference-network.md 1.3E). Shared by the per-face colours of the network inputs and the nn
// module's CPU patch samplers, so all of them read a map exactly as grid_sample does.
#pragma once

#include <cmath>
#include <cstdint>

namespace texsal {

/// Up to 4 texels of a w x h map (row-major index y * w + x); texels outside the map have weight
/// 0 and index 0, so a caller may skip weight-0 taps or read them harmlessly.
struct SampleTaps {
  int64_t index[4];
  float weight[4];
};

/// grid_sample's grid coordinate in [-1, 1] to a pixel coordinate (align_corners=True).
inline float grid_to_pixel(float g, int64_t size) {
  return (g + 1.f) * 0.5f * static_cast<float>(size - 1);
}

/// Bilinear taps at pixel coordinates (ix, iy).
inline SampleTaps bilinear_taps(float ix, float iy, int64_t w, int64_t h) {
  SampleTaps t{};
  const float fx = std::floor(ix), fy = std::floor(iy);
  const int64_t x0 = static_cast<int64_t>(fx), y0 = static_cast<int64_t>(fy);
  const float ax = ix - fx, ay = iy - fy;
  const float wts[4] = {(1 - ax) * (1 - ay), ax * (1 - ay), (1 - ax) * ay, ax * ay};
  const int64_t xs[4] = {x0, x0 + 1, x0, x0 + 1}, ys[4] = {y0, y0, y0 + 1, y0 + 1};
  for (int q = 0; q < 4; ++q) {
    const bool in = xs[q] >= 0 && xs[q] < w && ys[q] >= 0 && ys[q] < h;
    t.index[q] = in ? ys[q] * w + xs[q] : 0;
    t.weight[q] = in ? wts[q] : 0.f;
  }
  return t;
}

/// Nearest taps (grid_sample's round half to even) at pixel coordinates (ix, iy): one texel.
inline SampleTaps nearest_taps(float ix, float iy, int64_t w, int64_t h) {
  SampleTaps t{};
  const int64_t x = static_cast<int64_t>(std::nearbyint(ix));
  const int64_t y = static_cast<int64_t>(std::nearbyint(iy));
  const bool in = x >= 0 && x < w && y >= 0 && y < h;
  t.index[0] = in ? y * w + x : 0;
  t.weight[0] = in ? 1.f : 0.f;
  return t;
}

}  // namespace texsal
