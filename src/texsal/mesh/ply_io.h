// Binary PLY output (little endian): vertices with optional colours and faces with optional
// per-face colours. For heat maps in MeshLab, CloudCompare and Blender.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "texsal/mesh/textured_mesh.h"

namespace texsal {

/// Writes positions and faces; `face_rgb` (#F x 3 sRGB bytes) adds red/green/blue face properties,
/// mesh.colors (linear, [0,1]) adds vertex colours converted to sRGB bytes. Atomic.
void save_ply(const TexturedMesh& mesh, const std::string& path,
              const std::vector<uint8_t>& face_rgb = {});

}  // namespace texsal
