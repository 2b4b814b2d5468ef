#include "texsal/texture/uv_grid.h"

#include <algorithm>

namespace texsal {

std::vector<float> compute_uv_grids(const TexturedMesh& mesh, bool expand) {
  const int32_t nf = mesh.num_faces();
  std::vector<float> grid(static_cast<size_t>(nf) * kGridSize * kGridSize * 3, 0.f);
  for (int32_t f = 0; f < nf; ++f) {
    // Float arithmetic in the published order (g = 2 uv - 1, then the keep_aspect_ratio square).
    float x[3], y[3];
    for (int c = 0; c < 3; ++c) {
      const Eigen::Vector2f uv = mesh.corner_uv(f, c);
      x[c] = 2.f * uv.x() - 1.f;
      y[c] = 2.f * uv.y() - 1.f;
    }
    const float x_lo = std::min({x[0], x[1], x[2]}), x_hi = std::max({x[0], x[1], x[2]});
    const float y_lo = std::min({y[0], y[1], y[2]}), y_hi = std::max({y[0], y[1], y[2]});
    const float w = x_hi - x_lo, h = y_hi - y_lo;
    float x0, y0, sx, sy;
    if (!expand) {
      x0 = x_lo;
      y0 = y_lo;
      sx = w;
      sy = h;
    } else if (w <= h) {  // ties go here, as argmin of (w, h) picks index 0
      x0 = x_lo - (h - w) / 2.f;
      y0 = y_lo;
      sx = sy = h;
    } else {
      x0 = x_lo;
      y0 = y_lo - (w - h) / 2.f;
      sx = sy = w;
    }
    float* out = grid.data() + static_cast<size_t>(f) * kGridSize * kGridSize * 3;
    for (int i = 0; i < kGridSize; ++i) {
      const float xi = x0 + static_cast<float>(i) * sx / 8.f;
      for (int j = 0; j < kGridSize; ++j) {
        float* cell = out + (i * kGridSize + j) * 3;
        cell[0] = xi;
        cell[1] = y0 + static_cast<float>(j) * sy / 8.f;
        cell[2] = 0.f;
      }
    }
  }
  return grid;
}

std::vector<float> face_color_variance(const TexturedMesh& mesh, Filter filter) {
  const int32_t nf = mesh.num_faces();
  std::vector<float> variance(static_cast<size_t>(nf), 0.f);
  const std::vector<float> grid = compute_uv_grids(mesh);
  constexpr int kCells = kGridSize * kGridSize;
  for (int32_t f = 0; f < nf; ++f) {
    const Material* material = mesh.face_material(f);
    if (!material || material->base_color_image == kNone) continue;
    const float* cells = grid.data() + static_cast<size_t>(f) * kCells * 3;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sum2 = Eigen::Vector3d::Zero();
    for (int k = 0; k < kCells; ++k) {
      const Eigen::Vector2f uv((cells[3 * k] + 1.f) * 0.5f, (cells[3 * k + 1] + 1.f) * 0.5f);
      const Eigen::Vector3d c =
          sample_material(mesh, *material, uv, filter).head<3>().cast<double>();
      sum += c;
      sum2 += c.cwiseProduct(c);
    }
    const Eigen::Vector3d mean = sum / kCells;
    const Eigen::Vector3d var = (sum2 / kCells - mean.cwiseProduct(mean)).cwiseMax(0.0);
    variance[f] = static_cast<float>(var.sum());
  }
  return variance;
}

}  // namespace texsal
