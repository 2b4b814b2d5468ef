// TexturedMesh: the in-memory mesh every texsal module works on.
//
// Flat, contiguous, row-major arrays indexed by int32 (pmp / geometry-central style), so that a
// tensor can wrap them (torch::from_blob) and Embree can share them. UVs are per corner: each face
// corner has its own index into `uvs`, so UV seams survive load, simplify and save.
// Face order is the file's order (docs/design.md): OBJ faces in file order with polygons
// fan-triangulated (v0, vi, vi+1); glTF primitives in node-traversal order.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "texsal/mesh/image.h"

namespace texsal {

/// Sentinel for "no index" in every index array (no UV, no material, no neighbour, no image).
inline constexpr int32_t kNone = -1;

enum class WrapMode { kRepeat, kClampToEdge, kMirroredRepeat };

/// Texture-coordinate transform of a material (OBJ map_Kd -o/-s, glTF KHR_texture_transform), in
/// texsal's v-up UV space: uv' = offset + R(rotation) * (scale .* uv), with
/// R(r) = [[cos r, -sin r], [sin r, cos r]] (counter-clockwise with v up). A glTF
/// KHR_texture_transform, defined in glTF's v-down space as o + Rk(r) S uv with
/// Rk(r) = [[cos r, sin r], [-sin r, cos r]] (the spec's worked example, what viewers do), is
/// converted at load time (gltf_io.h): rotation r and scale s unchanged,
/// offset = (ox + sin r * sy, 1 - oy - cos r * sy).
struct UvTransform {
  std::array<float, 2> offset{0.f, 0.f};
  std::array<float, 2> scale{1.f, 1.f};
  float rotation = 0.f;  ///< radians
  bool is_identity() const {
    return offset[0] == 0.f && offset[1] == 0.f && scale[0] == 1.f && scale[1] == 1.f &&
           rotation == 0.f;
  }
};

struct Material {
  std::string name;
  std::array<float, 4> base_color{1.f, 1.f, 1.f,
                                  1.f};  ///< linear RGBA factor (OBJ Kd, glTF factor)
  int32_t base_color_image = kNone;      ///< index into TexturedMesh::images, or kNone
  WrapMode wrap_u = WrapMode::kRepeat;
  WrapMode wrap_v = WrapMode::kRepeat;
  UvTransform uv_transform;
};

struct TexturedMesh {
  std::vector<float> positions;  ///< #V x 3, model units
  std::vector<int32_t> faces;    ///< #F x 3 vertex indices, counter-clockwise = front
  std::vector<float> uvs;        ///< #UV x 2 texture coordinates (u, v), v up (OBJ/GL convention)
  std::vector<int32_t>
      face_uvs;  ///< #F x 3 corner indices into uvs, kNone where a corner has no UV
  std::vector<int32_t> face_materials;  ///< #F material index into materials, or kNone
  std::vector<Material> materials;
  std::vector<Image> images;  ///< decoded images referenced by materials
  std::vector<float> colors;  ///< #V x 3 vertex colours in [0,1], or empty
  std::string source_path;    ///< file it was loaded from, for messages

  int32_t num_vertices() const { return static_cast<int32_t>(positions.size() / 3); }
  int32_t num_faces() const { return static_cast<int32_t>(faces.size() / 3); }
  int32_t num_uvs() const { return static_cast<int32_t>(uvs.size() / 2); }
  bool has_uvs() const { return !uvs.empty(); }

  Eigen::Vector3f position(int32_t v) const {
    return {positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]};
  }
  int32_t face_vertex(int32_t f, int c) const { return faces[3 * f + c]; }
  /// The UV of corner c of face f, or (0,0) when the corner has no UV.
  Eigen::Vector2f corner_uv(int32_t f, int c) const {
    const int32_t t = face_uvs.empty() ? kNone : face_uvs[3 * f + c];
    return t == kNone ? Eigen::Vector2f(0.f, 0.f) : Eigen::Vector2f(uvs[2 * t], uvs[2 * t + 1]);
  }
  /// The image used by face f's material, or nullptr.
  const Image* face_image(int32_t f) const;
  const Material* face_material(int32_t f) const;
};

/// Checks array sizes, index ranges and finite values. Throws InvalidInputError naming
/// `mesh.source_path` and the first offending vertex or face, e.g.
/// "spot.obj: face 12 references vertex 3001 but the mesh has 2930 vertices".
void validate(const TexturedMesh& mesh);

/// Number of faces whose area is zero (or below `relative_eps` times the squared bbox diagonal).
int64_t count_degenerate_faces(const TexturedMesh& mesh, double relative_eps = 1e-14);

/// Axis-aligned bounding box of the positions (min, max); zeros for an empty mesh.
std::pair<Eigen::Vector3d, Eigen::Vector3d> bounding_box(const TexturedMesh& mesh);

}  // namespace texsal
