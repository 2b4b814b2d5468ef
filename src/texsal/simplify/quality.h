// How far a simplified mesh is from its input: symmetric surface distances (Hausdorff and RMS, as
// fractions of the input's bounding-box diagonal), the same weighted by saliency, and the texture
// colour error. Distances are point-to-triangle via TriangleBvh (bvh.h); O(N log #F) for N samples.
#pragma once

#include <cstdint>
#include <vector>

#include "texsal/mesh/textured_mesh.h"

namespace texsal {

struct QualityOptions {
  /// Surface samples per direction (area-uniform, seeded), on top of every vertex of the mesh.
  int64_t samples = 100000;
  uint64_t seed = 1;
  /// Compute the texture colour error (needs the images decoded).
  bool color = true;
};

struct QualityReport {
  double diagonal = 0.0;   ///< input bounding-box diagonal, model units
  double hausdorff = 0.0;  ///< max over both directions of the distance / diagonal
  double rms = 0.0;        ///< sqrt(mean d^2) over the samples of both directions / diagonal
  double forward_hausdorff = 0.0;   ///< input samples -> output surface / diagonal
  double backward_hausdorff = 0.0;  ///< output samples -> input surface / diagonal
  /// With saliency (else 0): each sample weighted by s in [0, 1], the input saliency clamped at 0
  /// and divided by its maximum (an output sample takes the saliency of the closest input face).
  /// weighted_rms = sqrt(sum s d^2 / sum s) / diagonal; weighted_hausdorff = max s d / diagonal.
  double weighted_rms = 0.0;
  double weighted_hausdorff = 0.0;
  /// Texture colour error: at each area-uniform input sample, the input's colour (material, uv,
  /// bilinear) against the output's colour at the closest output point facing the same side
  /// (its interpolated uv; the closest of any side if none does), RGB in [0, 1] as stored (sRGB);
  /// per-channel RMS over the samples. The vertex samples do not count: a vertex on a seam or a
  /// material boundary has no one colour. The facing test keeps the back layer of a two-sided
  /// sheet (the same positions, reversed) from answering for the front. So a mesh against
  /// itself gives 0; without both rules IridescenceLamp gave 0.0186 and bulldog 0.0201, the
  /// whole of what a simplified copy scored at 16K faces.
  double color_rms = 0.0;
  int64_t forward_samples = 0;
  int64_t backward_samples = 0;
};

/// `input_saliency` is empty or #F(input) values. Throws InvalidInputError if its size is wrong or
/// either mesh has no faces.
QualityReport measure_quality(const TexturedMesh& input, const TexturedMesh& output,
                              const std::vector<float>& input_saliency = {},
                              const QualityOptions& options = {});

}  // namespace texsal
