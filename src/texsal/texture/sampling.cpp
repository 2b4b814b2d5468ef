#include "texsal/texture/sampling.h"

#include <algorithm>
#include <cmath>

namespace texsal {

double wrap_coordinate(double t, WrapMode mode) {
  switch (mode) {
    case WrapMode::kRepeat:
      return t - std::floor(t);
    case WrapMode::kClampToEdge:
      return std::clamp(t, 0.0, 1.0);
    case WrapMode::kMirroredRepeat: {
      const double m = t - 2.0 * std::floor(t / 2.0);  // [0, 2)
      return m <= 1.0 ? m : 2.0 - m;
    }
  }
  return t;
}

namespace {

// Wraps an integer texel index into [0, n).
int wrap_index(long i, int n, WrapMode mode) {
  switch (mode) {
    case WrapMode::kRepeat: {
      const long m = i % n;
      return static_cast<int>(m < 0 ? m + n : m);
    }
    case WrapMode::kClampToEdge:
      return static_cast<int>(std::clamp<long>(i, 0, n - 1));
    case WrapMode::kMirroredRepeat: {
      const long period = 2L * n;
      long m = i % period;
      if (m < 0) m += period;
      return static_cast<int>(m < n ? m : period - 1 - m);
    }
  }
  return 0;
}

Eigen::Vector4f texel(const Image& image, int x, int y) {
  const uint8_t* p = image.pixel(x, y);
  constexpr float s = 1.f / 255.f;
  switch (image.channels) {
    case 1:
      return {p[0] * s, p[0] * s, p[0] * s, 1.f};
    case 2:
      return {p[0] * s, p[0] * s, p[0] * s, p[1] * s};
    case 3:
      return {p[0] * s, p[1] * s, p[2] * s, 1.f};
    default:
      return {p[0] * s, p[1] * s, p[2] * s, p[3] * s};
  }
}

}  // namespace

Eigen::Vector4f sample_image(const Image& image, Eigen::Vector2f uv, WrapMode wrap_u,
                             WrapMode wrap_v, Filter filter) {
  if (image.empty()) return Eigen::Vector4f::Ones();
  const int w = image.width, h = image.height;
  // Continuous texel coordinates: x right, y down from the top row (v up in UV space).
  const double fx = static_cast<double>(uv.x()) * w - 0.5;
  const double fy = (1.0 - static_cast<double>(uv.y())) * h - 0.5;
  if (filter == Filter::kNearest) {
    // Nearest texel: wrap the coordinate first so repeat/mirror select whole texels.
    const double u = wrap_coordinate(uv.x(), wrap_u);
    const double v = wrap_coordinate(uv.y(), wrap_v);
    const int x = std::min(w - 1, static_cast<int>(std::floor(u * w)));
    const int y = std::min(h - 1, static_cast<int>(std::floor((1.0 - v) * h)));
    return texel(image, std::max(0, x), std::max(0, y));
  }
  const double x0f = std::floor(fx), y0f = std::floor(fy);
  const float ax = static_cast<float>(fx - x0f), ay = static_cast<float>(fy - y0f);
  const long x0 = static_cast<long>(x0f), y0 = static_cast<long>(y0f);
  const int xa = wrap_index(x0, w, wrap_u), xb = wrap_index(x0 + 1, w, wrap_u);
  const int ya = wrap_index(y0, h, wrap_v), yb = wrap_index(y0 + 1, h, wrap_v);
  const Eigen::Vector4f top = (1.f - ax) * texel(image, xa, ya) + ax * texel(image, xb, ya);
  const Eigen::Vector4f bottom = (1.f - ax) * texel(image, xa, yb) + ax * texel(image, xb, yb);
  return (1.f - ay) * top + ay * bottom;
}

Eigen::Vector2f apply_uv_transform(const UvTransform& t, Eigen::Vector2f uv) {
  if (t.is_identity()) return uv;
  const float su = t.scale[0] * uv.x(), sv = t.scale[1] * uv.y();
  const float c = std::cos(t.rotation), s = std::sin(t.rotation);
  return {t.offset[0] + c * su - s * sv, t.offset[1] + s * su + c * sv};
}

Eigen::Vector4f sample_material(const TexturedMesh& mesh, const Material& material,
                                Eigen::Vector2f uv, Filter filter) {
  const Eigen::Vector4f factor(material.base_color[0], material.base_color[1],
                               material.base_color[2], material.base_color[3]);
  if (material.base_color_image == kNone) return factor;
  const Image& image = mesh.images[material.base_color_image];
  const Eigen::Vector2f t = apply_uv_transform(material.uv_transform, uv);
  return sample_image(image, t, material.wrap_u, material.wrap_v, filter).cwiseProduct(factor);
}

}  // namespace texsal
