#include "texsal/texture/colormap.h"

#include <algorithm>
#include <cmath>

#include "texsal/mesh/error.h"

namespace texsal {

Colormap parse_colormap(const std::string& name) {
  if (name == "turbo") return Colormap::kTurbo;
  if (name == "viridis") return Colormap::kViridis;
  throw InvalidInputError("unknown colour map '" + name + "'; use turbo or viridis");
}

namespace {

// Polynomial fits, accurate to about 1/255: turbo by Anton Mikhailov (Google, Apache-2.0 fit
// published with the map), viridis by Matt Zucker's degree-6 fit of the matplotlib table.
std::array<double, 3> turbo(double t) {
  const double r =
      0.13572138 +
      t * (4.61539260 +
           t * (-42.66032258 + t * (132.13108234 + t * (-152.94239396 + t * 59.28637943))));
  const double g =
      0.09140261 +
      t * (2.19418839 + t * (4.84296658 + t * (-14.18503333 + t * (4.27729857 + t * 2.82956604))));
  const double b =
      0.10667330 +
      t * (12.64194608 +
           t * (-60.58204836 + t * (110.36276771 + t * (-89.90310912 + t * 27.34824973))));
  return {r, g, b};
}

std::array<double, 3> viridis(double t) {
  const double c0[3] = {0.2777273272234177, 0.005407344544966578, 0.3340998053353061};
  const double c1[3] = {0.1050930431085774, 1.404613529898575, 1.384590162594685};
  const double c2[3] = {-0.3308618287255563, 0.214847559468213, 0.09509516302823659};
  const double c3[3] = {-4.634230498983486, -5.799100973351585, -19.33244095627987};
  const double c4[3] = {6.228269936347081, 14.17993336680509, 56.69055260068105};
  const double c5[3] = {4.776384997670288, -13.74514537774601, -65.35303263337234};
  const double c6[3] = {-5.435455855934631, 4.645852612178535, 26.3124352495832};
  std::array<double, 3> out{};
  for (int k = 0; k < 3; ++k) {
    out[k] =
        c0[k] + t * (c1[k] + t * (c2[k] + t * (c3[k] + t * (c4[k] + t * (c5[k] + t * c6[k])))));
  }
  return out;
}

}  // namespace

std::array<uint8_t, 3> colormap_rgb(Colormap map, float t) {
  const double x = std::isfinite(t) ? std::clamp(static_cast<double>(t), 0.0, 1.0) : 0.0;
  const std::array<double, 3> c = map == Colormap::kTurbo ? turbo(x) : viridis(x);
  std::array<uint8_t, 3> rgb{};
  for (int k = 0; k < 3; ++k) {
    rgb[k] = static_cast<uint8_t>(std::lround(std::clamp(c[k], 0.0, 1.0) * 255.0));
  }
  return rgb;
}

}  // namespace texsal
