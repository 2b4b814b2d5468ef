#include "texsal/mesh/ply_io.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "texsal/mesh/atomic_file.h"
#include "texsal/mesh/error.h"

namespace texsal {

namespace {
uint8_t to_srgb_byte(float linear) {
  const float c = std::clamp(linear, 0.f, 1.f);
  const float s = c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.f / 2.4f) - 0.055f;
  return static_cast<uint8_t>(std::lround(s * 255.f));
}
template <typename T>
void put(std::string& buf, T v) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &v, sizeof(T));
  buf.append(bytes, sizeof(T));
}
}  // namespace

void save_ply(const TexturedMesh& mesh, const std::string& path,
              const std::vector<uint8_t>& face_rgb) {
  const int32_t nv = mesh.num_vertices(), nf = mesh.num_faces();
  const bool vcol = !mesh.colors.empty();
  const bool fcol = !face_rgb.empty();
  if (fcol && face_rgb.size() != static_cast<size_t>(nf) * 3) {
    throw Error(path + ": internal error, face colours do not match the face count");
  }
  std::string buf = "ply\nformat binary_little_endian 1.0\ncomment texsal\n";
  buf += "element vertex " + std::to_string(nv) +
         "\nproperty float x\nproperty float y\nproperty float z\n";
  if (vcol) buf += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  buf += "element face " + std::to_string(nf) + "\nproperty list uchar int vertex_indices\n";
  if (fcol) buf += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  buf += "end_header\n";
  buf.reserve(buf.size() + static_cast<size_t>(nv) * 15 + static_cast<size_t>(nf) * 16);
  for (int32_t v = 0; v < nv; ++v) {
    for (int k = 0; k < 3; ++k) put(buf, mesh.positions[3 * v + k]);
    if (vcol)
      for (int k = 0; k < 3; ++k) put(buf, to_srgb_byte(mesh.colors[3 * v + k]));
  }
  for (int32_t f = 0; f < nf; ++f) {
    put(buf, static_cast<uint8_t>(3));
    for (int c = 0; c < 3; ++c) put(buf, static_cast<int32_t>(mesh.faces[3 * f + c]));
    if (fcol)
      for (int k = 0; k < 3; ++k) put(buf, face_rgb[3 * f + k]);
  }
  write_file_atomic(path, buf);
}

}  // namespace texsal
