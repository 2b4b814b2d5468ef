// Format dispatch for mesh files by extension: .obj (OBJ+MTL), .gltf / .glb (glTF 2.0).
#pragma once

#include <string>

#include "texsal/mesh/textured_mesh.h"

namespace texsal {

struct LoadOptions {
  /// Decode base-colour images. Off for tools that only need geometry.
  bool load_images = true;
  /// A material whose texture file is missing or undecodable: true throws (the default, since
  /// saliency on a textured mesh without its texture is wrong); false warns and drops the texture.
  bool require_images = true;
};

/// Loads and validates (textured_mesh.h validate()). Throws IOError / InvalidInputError whose
/// message names the file, the place and the fix.
TexturedMesh load_mesh(const std::string& path, const LoadOptions& options = {});

/// Saves by extension: .obj writes OBJ + MTL and copies the images beside it; .glb embeds images.
/// Atomic per file.
void save_mesh(const TexturedMesh& mesh, const std::string& path);

/// Lower-case extension with the dot (".obj"), "" if none.
std::string file_extension(const std::string& path);

}  // namespace texsal
