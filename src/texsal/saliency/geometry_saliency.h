// Mesh saliency of Lee, Varshney, Jacobs 2005 ("Mesh saliency", SIGGRAPH), per face.
//
// Per welded vertex v with mean curvature H (mesh/curvature.h, Meyer et al. 2003):
//   G(v, s) = sum_{x : |x - v| < 2 s} H(x) exp(-|x - v|^2 / (2 s^2)) / sum_{same x} exp(...)
//   S_i(v)  = |G(v, s_i) - G(v, 2 s_i)|,  s_i in {2, 3, 4, 5, 6} x epsilon,
//   S(v)    = sum_i N(S_i(v)), N = normalise to [0,1] then x (global max - mean of the other local
//             maxima over the 1-ring)^2 (surface_filters.h normalize_and_suppress);
// per face: the mean of its three corners' S, min-max normalised to [0,1].
// epsilon = 0.3 % of the mesh size. Lee et al. take the bounding-box diagonal; that is not
// invariant to rotation, so the default size is invariant_diameter() (equal to the box diagonal
// for box-like shapes); ScaleReference::kAxisAlignedDiagonal gives the literal choice.
// The result is invariant to uniform scale (H ~ 1/L and every S_i is normalised) and to rigid
// motion (only distances are used).
//
// Neighbourhoods come from a uniform grid of cells of 12 epsilon (gaussian_averages): O(#V k)
// time, k = vertices within 24 epsilon, O(#V) memory; parallel with oneTBB.
#pragma once

#include <vector>

#include "texsal/mesh/textured_mesh.h"

namespace texsal {

enum class ScaleReference {
  kInvariantDiameter,    ///< 2 x max distance from the area-weighted centroid (default)
  kAxisAlignedDiagonal,  ///< the axis-aligned bounding-box diagonal (Lee et al., rotation-variant)
};

struct GeometrySaliencyOptions {
  double epsilon_fraction = 0.003;  ///< epsilon as a fraction of the mesh size (Lee et al.: 0.3 %)
  std::vector<double> scales{2, 3, 4, 5, 6};  ///< sigma_i / epsilon
  double cutoff = 2.0;  ///< neighbourhood radius in sigmas (Lee et al.: 2 sigma)
  /// Sources merged per cell of this many sigmas in dense regions (surface_filters.h); 0 = exact.
  /// On ToyCar the map agrees with the exact sums to CC 0.99948 (mean |diff| 0.0034) at 1/7 of the
  /// cost; on bob (uniform tessellation) to CC 0.99997.
  double cluster_fraction = 0.25;
  ScaleReference scale_reference = ScaleReference::kInvariantDiameter;
  /// Weight each vertex by its mixed Voronoi area in the Gaussian averages (more robust to uneven
  /// tessellation; Lee et al. weight vertices equally, the default).
  bool area_weighted = false;
};

struct GeometrySaliency {
  std::vector<float> face;    ///< #F in [0,1]
  std::vector<float> vertex;  ///< #welded vertices, S(v) before the per-face step
  double epsilon = 0;         ///< model units
};

/// Throws InvalidInputError for an empty mesh or non-positive options. O(#V k), see above.
GeometrySaliency geometry_saliency(const TexturedMesh& mesh,
                                   const GeometrySaliencyOptions& options = {});

}  // namespace texsal
