#include "texsal/saliency/classical.h"

#include <cmath>

#include "texsal/mesh/error.h"
#include "texsal/mesh/geometry.h"
#include "texsal/saliency/surface_filters.h"

namespace texsal {

SaliencyMethod parse_saliency_method(const std::string& name) {
  if (name == "geometry") return SaliencyMethod::kGeometry;
  if (name == "texture") return SaliencyMethod::kTexture;
  if (name == "classical") return SaliencyMethod::kClassical;
  throw InvalidInputError("--method '" + name + "' is unknown; use geometry, texture or classical");
}

const char* saliency_method_name(SaliencyMethod method) {
  switch (method) {
    case SaliencyMethod::kGeometry:
      return "geometry";
    case SaliencyMethod::kTexture:
      return "texture";
    case SaliencyMethod::kClassical:
      return "classical";
  }
  return "classical";
}

double texturedness_score(const FaceColors& colors, const std::vector<float>& areas) {
  const size_t nf = colors.detail.size();
  double total = 0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (size_t f = 0; f < nf; ++f) {
    mean +=
        areas[f] * Eigen::Vector3d(colors.lab[3 * f], colors.lab[3 * f + 1], colors.lab[3 * f + 2]);
    total += areas[f];
  }
  if (!(total > 0)) return 0;
  mean /= total;
  double s = 0;
  for (size_t f = 0; f < nf; ++f) {
    const Eigen::Vector3d c(colors.lab[3 * f], colors.lab[3 * f + 1], colors.lab[3 * f + 2]);
    s += areas[f] * ((c - mean).norm() + colors.detail[f]);
  }
  return s / total;
}

SaliencyPrediction predict_classical(const TexturedMesh& mesh, SaliencyMethod method,
                                     const ClassicalOptions& options) {
  if (!(options.max_texture_weight >= 0 && options.max_texture_weight <= 1) ||
      !(options.texturedness_half > 0)) {
    throw InvalidInputError(
        "classical saliency: max_texture_weight must be in [0,1] and texturedness_half > 0");
  }
  SaliencyPrediction out;
  if (method != SaliencyMethod::kGeometry && !has_surface_color(mesh)) {
    out.warnings.push_back((mesh.source_path.empty() ? std::string("mesh") : mesh.source_path) +
                           ": no texture, vertex colours or distinct material colours; method '" +
                           saliency_method_name(method) + "' falls back to 'geometry'");
    method = SaliencyMethod::kGeometry;
  }
  out.method_used = method;
  if (method == SaliencyMethod::kGeometry) {
    out.values = geometry_saliency(mesh, options.geometry).face;
    return out;
  }
  const TextureSaliency tex = texture_saliency(mesh, options.texture);
  const FaceGeometry geo = compute_face_geometry(mesh.positions, mesh.faces);
  const double s = texturedness_score(tex.colors, geo.areas);
  out.texturedness = s / (s + options.texturedness_half);
  if (method == SaliencyMethod::kTexture) {
    out.values = tex.face;
    out.texture_weight = 1;
    return out;
  }
  const std::vector<float> g = geometry_saliency(mesh, options.geometry).face;
  const double w = options.max_texture_weight * out.texturedness;
  out.texture_weight = w;
  std::vector<float> v(g.size());
  for (size_t f = 0; f < v.size(); ++f) v[f] = static_cast<float>((1 - w) * g[f] + w * tex.face[f]);
  out.values = normalize01(std::move(v));
  return out;
}

}  // namespace texsal
