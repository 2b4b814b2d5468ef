#include "texsal/texture/heatmap.h"

#include <algorithm>
#include <cmath>

#include "texsal/mesh/error.h"

namespace texsal {

float srgb_to_linear(float c) {
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

float linear_to_srgb(float c) {
  return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.f / 2.4f) - 0.055f;
}

std::array<float, 2> normalize_values(const std::vector<float>& values,
                                      const HeatmapOptions& options,
                                      std::vector<float>* normalized) {
  float lo = options.lo, hi = options.hi;
  if (options.range != RangeMode::kFixed && !values.empty()) {
    if (options.range == RangeMode::kMinMax) {
      const auto [mn, mx] = std::minmax_element(values.begin(), values.end());
      lo = *mn;
      hi = *mx;
    } else {
      std::vector<float> sorted = values;
      const size_t n = sorted.size();
      const size_t a = static_cast<size_t>(0.01 * static_cast<double>(n - 1));
      const size_t b = static_cast<size_t>(0.99 * static_cast<double>(n - 1));
      std::nth_element(sorted.begin(), sorted.begin() + a, sorted.end());
      lo = sorted[a];
      std::nth_element(sorted.begin(), sorted.begin() + b, sorted.end());
      hi = sorted[b];
    }
  }
  normalized->resize(values.size());
  const float span = hi - lo;
  for (size_t i = 0; i < values.size(); ++i) {
    (*normalized)[i] = span > 0.f ? std::clamp((values[i] - lo) / span, 0.f, 1.f) : 0.5f;
  }
  return {lo, hi};
}

TexturedMesh make_heatmap_mesh(const TexturedMesh& mesh, const std::vector<float>& values,
                               const HeatmapOptions& options) {
  const int32_t nf = mesh.num_faces();
  if (static_cast<int32_t>(values.size()) != nf) {
    throw InvalidInputError(mesh.source_path + ": " + std::to_string(values.size()) +
                            " values for " + std::to_string(nf) + " faces");
  }
  std::vector<float> t;
  normalize_values(values, options, &t);
  TexturedMesh out;
  out.source_path = mesh.source_path;
  out.positions.resize(static_cast<size_t>(nf) * 9);
  out.colors.resize(static_cast<size_t>(nf) * 9);
  out.faces.resize(static_cast<size_t>(nf) * 3);
  if (mesh.has_uvs()) {
    out.uvs = mesh.uvs;
    out.face_uvs = mesh.face_uvs;
  }
  Material white;
  white.name = "heatmap";
  out.materials.push_back(white);
  out.face_materials.assign(static_cast<size_t>(nf), 0);
  for (int32_t f = 0; f < nf; ++f) {
    const std::array<uint8_t, 3> rgb = colormap_rgb(options.colormap, t[f]);
    for (int c = 0; c < 3; ++c) {
      const int32_t v = mesh.faces[3 * f + c];
      const int32_t nv = 3 * f + c;
      out.faces[nv] = nv;
      for (int k = 0; k < 3; ++k) {
        out.positions[3 * nv + k] = mesh.positions[3 * v + k];
        out.colors[3 * nv + k] = srgb_to_linear(static_cast<float>(rgb[k]) / 255.f);
      }
    }
  }
  return out;
}

}  // namespace texsal
