// Texture sampling with wrap modes and filters.
//
// Convention: texture coordinate (u, v) with v up (OBJ and OpenGL; glTF's v-down coordinates are
// flipped at load time, v = 1 - v_gltf). Texel centre (i, j) of a W x H image sits at
// u = (i + 0.5) / W, v = 1 - (j + 0.5) / H, with row j = 0 the top row of the file.
#pragma once

#include <Eigen/Core>

#include "texsal/mesh/image.h"
#include "texsal/mesh/textured_mesh.h"

namespace texsal {

enum class Filter { kNearest, kBilinear };

/// Maps one coordinate into [0,1) / [0,1] by the wrap mode.
double wrap_coordinate(double t, WrapMode mode);

/// RGBA in [0,1] (sRGB-encoded values as stored in the file; grey images replicate, missing alpha
/// is 1). An empty image samples as opaque white.
Eigen::Vector4f sample_image(const Image& image, Eigen::Vector2f uv, WrapMode wrap_u,
                             WrapMode wrap_v, Filter filter);

/// The material's UvTransform applied to uv (textured_mesh.h).
Eigen::Vector2f apply_uv_transform(const UvTransform& transform, Eigen::Vector2f uv);

/// The surface colour of a material at uv: material uv transform, wrap modes, image sample times
/// base colour factor. Without an image: the base colour factor.
Eigen::Vector4f sample_material(const TexturedMesh& mesh, const Material& material,
                                Eigen::Vector2f uv, Filter filter);

}  // namespace texsal
