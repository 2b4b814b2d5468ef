// Training-free saliency: the default of `texsal predict` (no weights needed).
//
//   geometry   Lee, Varshney, Jacobs 2005 on mean curvature (geometry_saliency.h)
//   texture    centre-surround contrast of the surface colour in CIELAB (texture_saliency.h)
//   classical  (1 - w) G + w T, min-max normalised, with w = max_texture_weight * tau and
//              tau = s / (s + texturedness_half) in [0,1), s = the area-weighted mean over faces of
//              (|c_f - mean c| + d_f) in Lab units (Delta E): how far a face's colour is from the
//              mesh's mean colour plus its in-face colour spread. A flat-coloured mesh has s = 0
//              and gets pure geometry; a strongly textured one approaches max_texture_weight (0.5
//              by default: on the paper's human data curvature separates salient faces slightly
//              better than colour variance, 87.18 % vs 82.17 %, so texture never outweighs
//              geometry).
// A mesh without surface colour (has_surface_color() false: no image, no vertex colours, one base
// colour) asked for texture or classical falls back to geometry, with a warning.
#pragma once

#include <string>
#include <vector>

#include "texsal/mesh/textured_mesh.h"
#include "texsal/saliency/geometry_saliency.h"
#include "texsal/saliency/texture_saliency.h"

namespace texsal {

enum class SaliencyMethod { kGeometry, kTexture, kClassical };

/// "geometry" | "texture" | "classical"; throws InvalidInputError naming the valid names.
SaliencyMethod parse_saliency_method(const std::string& name);
/// The name parse_saliency_method() accepts.
const char* saliency_method_name(SaliencyMethod method);

struct ClassicalOptions {
  GeometrySaliencyOptions geometry;
  TextureSaliencyOptions texture;
  double max_texture_weight = 0.5;  ///< w for a fully textured mesh, in [0,1]
  double texturedness_half = 10.0;  ///< s (Delta E) at which tau = 1/2
};

struct SaliencyPrediction {
  std::vector<float> values;  ///< #F in [0,1], the mesh's face order
  SaliencyMethod method_used = SaliencyMethod::kGeometry;
  std::vector<std::string> warnings;  ///< one line each, e.g. the texture-less fallback
  double texture_weight = 0;          ///< w used (classical), 1 for texture, 0 for geometry
  double texturedness = 0;            ///< tau (classical and texture)
};

/// Throws InvalidInputError for an empty mesh or bad options. Deterministic.
SaliencyPrediction predict_classical(const TexturedMesh& mesh, SaliencyMethod method,
                                     const ClassicalOptions& options = {});

/// s of the header comment (Delta E units) from face colours and areas.
double texturedness_score(const FaceColors& colors, const std::vector<float>& areas);

}  // namespace texsal
