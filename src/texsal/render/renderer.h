// Ray-traced pictures of a textured mesh and its per-face maps: the texture, a heat map of
// per-face values, or the heat map blended over the texture, shaded so the shape shows (a key
// light and a headlight on smooth normals, two-sided), anti-aliased where faces meet the
// background or each other. Every pixel is computed on its own, so the image does not depend on
// the thread count.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "texsal/mesh/image.h"
#include "texsal/mesh/textured_mesh.h"
#include "texsal/render/camera.h"
#include "texsal/texture/colormap.h"

namespace texsal::render {

enum class Shading {
  kTextured,  ///< the material colour (texture through the UVs, or its base colour)
  kHeat,      ///< the values through the colour map
  kBlend,     ///< the heat map over the texture, `blend` of heat
};

struct RenderOptions {
  int width = 1024;
  int height = 1024;
  Shading mode = Shading::kTextured;
  float blend = 0.6f;  ///< kBlend: weight of the heat colour over the texture, 0..1
  Colormap colormap = Colormap::kTurbo;
  /// Values mapped to the colour map's ends; lo == hi: the values' own minimum and maximum.
  float lo = 0.f, hi = 0.f;
  bool smooth_heat = false;  ///< heat interpolated between vertices instead of flat per face
  bool transparent = false;  ///< alpha 0 where nothing is hit, instead of `background`
  std::array<uint8_t, 3> background = {255, 255, 255};
  int samples = 3;  ///< anti-aliasing: samples x samples rays in pixels on a silhouette or edge
  int threads = 0;  ///< 0 = all cores
};

/// A rendered frame: `image` RGBA (alpha = coverage when transparent, else 255), the value range
/// the colours stand for, and how many pixels the mesh covers (any sample hit).
struct Frame {
  Image image;
  float lo = 0.f, hi = 1.f;
  int64_t covered_pixels = 0;
};

/// Holds the ray-casting scene and the shading data of one mesh (smooth normals on welded
/// vertices); render() may be called for any camera and values, also from several threads.
class Renderer {
 public:
  /// Throws InvalidInputError for a mesh without faces.
  explicit Renderer(const TexturedMesh& mesh);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// `face_values` (one per face) are needed for kHeat and kBlend; throws InvalidInputError when
  /// they are missing or of the wrong length, or for a size outside 1..16384.
  Frame render(const Camera& camera, const RenderOptions& options,
               const std::vector<float>* face_values = nullptr) const;

  /// Where surface points (face f at barycentric b, the mesh's frame) land in a width x height
  /// image of `camera`: pixel coordinates (as Camera::ray takes them) and whether the point is
  /// seen, i.e. the first surface along its ray from the eye is within 0.2 % of the bounding
  /// radius of it (the fixation dots of texsal render --fixations).
  struct ScreenPoint {
    double x = 0, y = 0;
    bool visible = false;
  };
  std::vector<ScreenPoint> project(
      const Camera& camera, int width, int height,
      const std::vector<std::pair<int32_t, std::array<float, 3>>>& surface_points) const;

  const BoundingSphere& sphere() const { return sphere_; }
  /// Whether the mesh has texture coordinates (textured mode falls back to its base colours).
  bool has_uvs() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  BoundingSphere sphere_;
};

}  // namespace texsal::render
