// glTF 2.0 (.gltf with external or embedded buffers/images, and .glb), via tinygltf.
#pragma once

#include <string>

#include "texsal/mesh/mesh_io.h"
#include "texsal/mesh/textured_mesh.h"

namespace texsal {

/// Loads the default scene (or scene 0, or every root node if there is no scene): node transforms
/// applied (matrix or TRS), each mesh instance expanded, TRIANGLES / TRIANGLE_STRIP / TRIANGLE_FAN
/// primitives, faces in node-traversal order (depth first, children in order, primitives in order).
/// Materials: baseColorFactor, baseColorTexture (sampler wrap modes, texCoord, KHR_texture_transform),
/// images embedded, in buffer views or external. Vertex colours COLOR_0 (float or normalised ints).
TexturedMesh load_gltf(const std::string& path, const LoadOptions& options = {});

/// Writes a binary glTF with positions, TEXCOORD_0 (corners with different UVs are split into
/// separate vertices, as glTF needs), COLOR_0 if present, materials and images embedded.
void save_glb(const TexturedMesh& mesh, const std::string& path);

}  // namespace texsal
