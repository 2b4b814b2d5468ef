#include "texsal/mesh/mesh_io.h"

#include <algorithm>
#include <cctype>
#include <filesystem>

#include "texsal/mesh/error.h"
#include "texsal/mesh/gltf_io.h"
#include "texsal/mesh/obj_io.h"

namespace texsal {

std::string file_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

TexturedMesh load_mesh(const std::string& path, const LoadOptions& options) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    throw IOError(path + ": no such file; check the path");
  }
  if (std::filesystem::is_directory(path, ec)) {
    throw IOError(path + ": is a folder; give a .obj, .gltf or .glb file");
  }
  const std::string ext = file_extension(path);
  TexturedMesh mesh;
  if (ext == ".obj") {
    mesh = load_obj(path, options);
  } else if (ext == ".gltf" || ext == ".glb") {
    mesh = load_gltf(path, options);
  } else {
    throw InvalidInputError(path + ": unknown mesh format '" + ext +
                            "'; texsal reads .obj (with .mtl), .gltf and .glb");
  }
  mesh.source_path = path;
  validate(mesh);
  return mesh;
}

void save_mesh(const TexturedMesh& mesh, const std::string& path) {
  const std::string ext = file_extension(path);
  if (ext == ".obj") {
    save_obj(mesh, path);
  } else if (ext == ".glb") {
    save_glb(mesh, path);
  } else {
    throw InvalidInputError(path + ": cannot write format '" + ext + "'; use .obj or .glb");
  }
}

}  // namespace texsal
