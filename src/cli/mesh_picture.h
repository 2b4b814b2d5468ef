// A picture of textured meshes for the CLI: an orthographic view with the texture, simple
// shading and the triangle edges drawn over it, so the face density of a simplification shows
// at a glance (`texsal simplify --picture`). A software z-buffer on the Canvas of canvas.h.
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "cli/canvas.h"
#include "texsal/mesh/textured_mesh.h"
#include "texsal/texture/colormap.h"
#include "texsal/texture/sampling.h"

namespace texsal::cli {

/// An orthographic camera: screen x along `right`, screen y (down) along -`up`, looking along
/// -`toward` (the viewer sits on the +`toward` side).
struct OrthoView {
  Eigen::Vector3d right, up, toward, center;
  double half_extent = 1.0;  ///< model units from the centre to the panel's edge
};

/// A view of the mesh's bounding box: y stays up (OBJ and glTF convention); the camera looks
/// along whichever of x and z the box is thinnest in, from its + side, so the larger of the
/// other two extents faces it (a character from the front, a cow from the side).
inline OrthoView box_view(const TexturedMesh& mesh) {
  const auto [lo, hi] = bounding_box(mesh);
  const Eigen::Vector3d ext = hi - lo;
  OrthoView v;
  v.center = 0.5 * (lo + hi);
  v.up = Eigen::Vector3d::UnitY();
  v.toward = ext.z() <= ext.x() ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  v.right = v.up.cross(v.toward);
  const double w = std::abs(ext.dot(v.right)), h = ext.y();
  v.half_extent = 0.52 * std::max({w, h, 1e-12});
  return v;
}

/// Draws `mesh` into the square [x0, x0+size) x [y0, y0+size) of `cv`: front faces only,
/// nearest first, coloured by their material at the pixel's UV (or, given `face_values`, by
/// those values over their maximum in the turbo map), shaded by how squarely they face the
/// viewer, with their edges darkened (pixels within 0.6 px of an edge).
inline void draw_mesh(Canvas& cv, const TexturedMesh& mesh, const OrthoView& v, int x0, int y0,
                      int size, const std::vector<float>* face_values = nullptr) {
  float vmax = 0.f;
  if (face_values != nullptr)
    for (float x : *face_values) vmax = std::max(vmax, x);
  std::vector<float> depth(static_cast<size_t>(size) * size,
                           -std::numeric_limits<float>::infinity());
  const double px_per_unit = 0.5 * size / v.half_extent;
  auto project = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d d = p - v.center;
    return Eigen::Vector3d(0.5 * size + d.dot(v.right) * px_per_unit,
                           0.5 * size - d.dot(v.up) * px_per_unit, d.dot(v.toward));
  };
  for (int32_t f = 0; f < mesh.num_faces(); ++f) {
    Eigen::Vector3d p[3], s[3];
    for (int c = 0; c < 3; ++c) {
      p[c] = mesh.position(mesh.faces[3 * f + c]).cast<double>();
      s[c] = project(p[c]);
    }
    // Signed area on screen (y down): counter-clockwise in the model is negative here.
    const double area2 = (s[1].x() - s[0].x()) * (s[2].y() - s[0].y()) -
                         (s[2].x() - s[0].x()) * (s[1].y() - s[0].y());
    if (!(area2 < 0)) continue;  // back-facing or degenerate
    const Eigen::Vector3d n = (p[1] - p[0]).cross(p[2] - p[0]).normalized();
    const double shade = 0.35 + 0.65 * std::abs(n.dot(v.toward));
    // Each corner's distance in pixels to the opposite edge, for the edge lines.
    double height[3];
    for (int c = 0; c < 3; ++c) {
      const Eigen::Vector3d& a = s[(c + 1) % 3];
      const Eigen::Vector3d& b = s[(c + 2) % 3];
      height[c] = std::abs(area2) / std::max(1e-12, std::hypot(b.x() - a.x(), b.y() - a.y()));
    }
    const Material* mat = face_values != nullptr ? nullptr : mesh.face_material(f);
    Eigen::Vector3f flat(0.8f, 0.8f, 0.8f);  // the face's colour unless its texture is sampled
    if (face_values != nullptr) {
      const auto c = colormap_rgb(Colormap::kTurbo, vmax > 0 ? (*face_values)[f] / vmax : 0.f);
      flat = Eigen::Vector3f(c[0], c[1], c[2]) / 255.f;
    }
    const int xmin =
        std::max(0, static_cast<int>(std::floor(std::min({s[0].x(), s[1].x(), s[2].x()}))));
    const int xmax =
        std::min(size - 1, static_cast<int>(std::ceil(std::max({s[0].x(), s[1].x(), s[2].x()}))));
    const int ymin =
        std::max(0, static_cast<int>(std::floor(std::min({s[0].y(), s[1].y(), s[2].y()}))));
    const int ymax =
        std::min(size - 1, static_cast<int>(std::ceil(std::max({s[0].y(), s[1].y(), s[2].y()}))));
    for (int y = ymin; y <= ymax; ++y) {
      for (int x = xmin; x <= xmax; ++x) {
        const double qx = x + 0.5, qy = y + 0.5;
        double b[3];
        for (int c = 0; c < 3; ++c) {
          const Eigen::Vector3d& a = s[(c + 1) % 3];
          const Eigen::Vector3d& e = s[(c + 2) % 3];
          b[c] = ((e.x() - a.x()) * (qy - a.y()) - (qx - a.x()) * (e.y() - a.y())) / area2;
        }
        if (b[0] < 0 || b[1] < 0 || b[2] < 0) continue;
        const float z = static_cast<float>(b[0] * s[0].z() + b[1] * s[1].z() + b[2] * s[2].z());
        float& dz = depth[static_cast<size_t>(y) * size + x];
        if (!(z > dz)) continue;
        dz = z;
        Eigen::Vector3f rgb = flat;
        if (mat != nullptr) {
          Eigen::Vector2f uv = Eigen::Vector2f::Zero();
          for (int c = 0; c < 3; ++c) uv += static_cast<float>(b[c]) * mesh.corner_uv(f, c);
          rgb = sample_material(mesh, *mat, uv, Filter::kBilinear).head<3>();
        }
        rgb *= static_cast<float>(shade);
        const double edge = std::min({b[0] * height[0], b[1] * height[1], b[2] * height[2]});
        if (edge < 0.6) rgb *= 0.45f;
        Rgb out;
        for (int k = 0; k < 3; ++k)
          out[k] = static_cast<uint8_t>(std::lround(255.f * std::clamp(rgb[k], 0.f, 1.f)));
        cv.set(x0 + x, y0 + y, out);
      }
    }
  }
}

struct PicturePanel {
  const TexturedMesh* mesh = nullptr;
  std::string caption;
  const std::vector<float>* face_values = nullptr;  ///< heat map instead of the texture
};

/// Panels side by side from one view (the first mesh's box), each under its caption.
inline Canvas picture_side_by_side(const std::vector<PicturePanel>& panels, int size) {
  constexpr int kMargin = 12, kCaption = 26;
  const int n = static_cast<int>(panels.size());
  Canvas cv(n * size + (n + 1) * kMargin, size + kCaption + 2 * kMargin);
  const OrthoView view = box_view(*panels.front().mesh);
  for (int i = 0; i < n; ++i) {
    const int x0 = kMargin + i * (size + kMargin);
    cv.text(x0, kMargin, panels[i].caption, 3, Rgb{30, 30, 30});
    draw_mesh(cv, *panels[i].mesh, view, x0, kMargin + kCaption, size, panels[i].face_values);
  }
  return cv;
}

}  // namespace texsal::cli
