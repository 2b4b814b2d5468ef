// Texture saliency: centre-surround contrast of the surface colour, measured on the surface.
//
// Design choice. The texture atlas is not treated as a flat picture: atlases have seams, padding,
// mirrored and re-used islands, so image-space saliency would compare texels that are far apart on
// the object and miss contrast across UV seams. Rendering views and projecting image saliency back
// would need a renderer, visibility and view sampling, and is slow. Instead each face gets its
// surface colour and the contrast is taken in 3-D, with the same machinery and scales as the
// geometric predictor (geometry_saliency.h), so the two maps are commensurable:
//  1. colour: n x n sub-triangle centroids inside the face (n from the face's texel footprint, 2
//     to `max_subdivision`; samples stay inside the triangle, so atlas padding is never read),
//     sampled bilinearly through the material (uv transform, wrap, base colour factor, vertex
//     colours), converted to CIELAB (D65); the face's mean colour c_f and its detail d_f = the
//     square root of the summed Lab variances (the paper's "texture colour variance", in Lab);
//  2. contrast: area-weighted Gaussian averages C(f, s) of c over faces whose centres are within
//     2 s, S_i = |C(s_i) - C(2 s_i)| (Euclidean Lab distance, ~ Delta E 1976) for s_i in
//     {2,...,6} x epsilon, epsilon = 0.3 % of invariant_diameter();
//  3. map: T = normalize01((1 - w) normalize01(sum_i N(S_i)) + w N(d)), N the LVJ suppression
//     over edge-adjacent faces, w = `detail_weight`.
// Invariant to scale and rigid motion (distances in units of epsilon; colours do not move).
// Cost: O(#F n^2) samples + O(#F k) for the neighbourhoods (k faces within 24 epsilon).
#pragma once

#include <vector>

#include "texsal/mesh/textured_mesh.h"

namespace texsal {

struct TextureSaliencyOptions {
  double epsilon_fraction = 0.003;
  std::vector<double> scales{2, 3, 4, 5, 6};  ///< sigma_i / epsilon
  double cutoff = 2.0;
  /// Sources merged per cell of this many sigmas in dense regions (surface_filters.h); 0 = exact.
  /// 1/3 (geometry uses 1/4): on ToyCar the map agrees with the exact sums to CC 0.99988 (mean
  /// |diff| 0.0015) at 1/17 of the cost.
  double cluster_fraction = 1.0 / 3.0;
  /// Weight of the in-face detail map against the contrast map, in [0,1].
  double detail_weight = 0.5;
  /// Samples per face: n x n with n = clamp(ceil(sqrt(texel area) / 2), 2, max_subdivision).
  int max_subdivision = 8;
};

struct FaceColors {
  std::vector<float> lab;     ///< #F x 3 mean CIELAB colour (L in [0,100])
  std::vector<float> detail;  ///< #F sqrt(sum of the Lab variances) over the face's samples
};

/// Surface colour of every face (step 1 above). Faces without a material are white.
FaceColors face_surface_colors(const TexturedMesh& mesh, int max_subdivision = 8);

/// True if the surface colour can vary: some face's material has an image, the mesh has vertex
/// colours, or two used materials differ in base colour.
bool has_surface_color(const TexturedMesh& mesh);

struct TextureSaliency {
  std::vector<float> face;  ///< #F in [0,1]
  FaceColors colors;
  double epsilon = 0;
};

/// Throws InvalidInputError for an empty mesh or bad options. A mesh with one flat colour gives
/// all zeros (classical.h checks has_surface_color() first and falls back to geometry).
TextureSaliency texture_saliency(const TexturedMesh& mesh,
                                 const TextureSaliencyOptions& options = {});

}  // namespace texsal
