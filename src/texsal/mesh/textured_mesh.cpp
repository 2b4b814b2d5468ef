#include "texsal/mesh/textured_mesh.h"

#include <Eigen/Geometry>  // Vector3d::cross in count_degenerate_faces
#include <cmath>
#include <limits>
#include <string>

#include "texsal/mesh/error.h"

namespace texsal {

const Material* TexturedMesh::face_material(int32_t f) const {
  if (face_materials.empty()) return nullptr;
  const int32_t m = face_materials[f];
  return m == kNone ? nullptr : &materials[m];
}

const Image* TexturedMesh::face_image(int32_t f) const {
  const Material* m = face_material(f);
  if (!m || m->base_color_image == kNone) return nullptr;
  return &images[m->base_color_image];
}

void validate(const TexturedMesh& mesh) {
  const std::string& src = mesh.source_path.empty() ? std::string("mesh") : mesh.source_path;
  if (mesh.positions.size() % 3 != 0)
    throw InvalidInputError(src + ": positions not a multiple of 3");
  if (mesh.faces.size() % 3 != 0) throw InvalidInputError(src + ": faces not a multiple of 3");
  if (mesh.faces.empty()) {
    throw InvalidInputError(src + ": the mesh has no faces; export it with triangles or polygons");
  }
  const int32_t nv = mesh.num_vertices(), nf = mesh.num_faces(), nt = mesh.num_uvs();
  for (int32_t v = 0; v < nv; ++v) {
    for (int k = 0; k < 3; ++k) {
      if (!std::isfinite(mesh.positions[3 * v + k])) {
        throw InvalidInputError(src + ": vertex " + std::to_string(v + 1) +
                                " has a non-finite coordinate (nan or inf); fix or remove it");
      }
    }
  }
  for (int32_t f = 0; f < nf; ++f) {
    for (int c = 0; c < 3; ++c) {
      const int32_t v = mesh.faces[3 * f + c];
      if (v < 0 || v >= nv) {
        throw InvalidInputError(
            src + ": face " + std::to_string(f) + " references vertex " + std::to_string(v + 1) +
            " but the mesh has " + std::to_string(nv) +
            " vertices (1-based); the file is truncated or its indices are wrong");
      }
    }
  }
  if (!mesh.face_uvs.empty()) {
    if (mesh.face_uvs.size() != mesh.faces.size()) {
      throw InvalidInputError(src + ": face_uvs must have 3 entries per face");
    }
    for (int32_t f = 0; f < nf; ++f) {
      for (int c = 0; c < 3; ++c) {
        const int32_t t = mesh.face_uvs[3 * f + c];
        if (t != kNone && (t < 0 || t >= nt)) {
          throw InvalidInputError(src + ": face " + std::to_string(f) +
                                  " references texture coordinate " + std::to_string(t + 1) +
                                  " but the mesh has " + std::to_string(nt));
        }
      }
    }
    for (float x : mesh.uvs) {
      if (!std::isfinite(x)) throw InvalidInputError(src + ": a texture coordinate is non-finite");
    }
  }
  if (!mesh.face_materials.empty()) {
    if (mesh.face_materials.size() != static_cast<size_t>(nf)) {
      throw InvalidInputError(src + ": face_materials must have one entry per face");
    }
    for (int32_t f = 0; f < nf; ++f) {
      const int32_t m = mesh.face_materials[f];
      if (m != kNone && (m < 0 || m >= static_cast<int32_t>(mesh.materials.size()))) {
        throw InvalidInputError(src + ": face " + std::to_string(f) + " has material " +
                                std::to_string(m) + " out of range");
      }
    }
  }
  for (const Material& m : mesh.materials) {
    if (m.base_color_image != kNone &&
        (m.base_color_image < 0 ||
         m.base_color_image >= static_cast<int32_t>(mesh.images.size()))) {
      throw InvalidInputError(src + ": material '" + m.name + "' references a missing image");
    }
  }
  if (!mesh.colors.empty() && mesh.colors.size() != mesh.positions.size()) {
    throw InvalidInputError(src + ": vertex colours must have 3 entries per vertex");
  }
}

std::pair<Eigen::Vector3d, Eigen::Vector3d> bounding_box(const TexturedMesh& mesh) {
  if (mesh.positions.empty()) return {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (int32_t v = 0; v < mesh.num_vertices(); ++v) {
    const Eigen::Vector3d p = mesh.position(v).cast<double>();
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return {lo, hi};
}

int64_t count_degenerate_faces(const TexturedMesh& mesh, double relative_eps) {
  const auto [lo, hi] = bounding_box(mesh);
  const double diag2 = (hi - lo).squaredNorm();
  int64_t count = 0;
  for (int32_t f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = mesh.position(mesh.faces[3 * f]).cast<double>();
    const Eigen::Vector3d b = mesh.position(mesh.faces[3 * f + 1]).cast<double>();
    const Eigen::Vector3d c = mesh.position(mesh.faces[3 * f + 2]).cast<double>();
    const double area2 = (b - a).cross(c - a).norm();  // twice the area
    if (area2 <= relative_eps * diag2) ++count;
  }
  return count;
}

}  // namespace texsal
