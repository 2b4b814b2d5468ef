// Wavefront OBJ + MTL (tinyobjloader).
#pragma once

#include <string>

#include "texsal/mesh/mesh_io.h"
#include "texsal/mesh/textured_mesh.h"

namespace texsal {

/// Per-corner texcoord indices are kept as in the file (`face_uvs`); polygons are fan-triangulated
/// in file order (v0, vi, vi+1); negative indices resolve relative to the current end; `v x y z r g b`
/// gives vertex colours; `map_Kd` options -o/-s set the material's UvTransform and -clamp on
/// selects kClampToEdge; every `usemtl` material is kept. Faces before any usemtl get kNone.
TexturedMesh load_obj(const std::string& path, const LoadOptions& options = {});

/// Writes OBJ + MTL (`<stem>.mtl` beside it) and copies each material's image next to the OBJ
/// (original bytes when known, else PNG). Each file atomically.
void save_obj(const TexturedMesh& mesh, const std::string& path);

}  // namespace texsal
