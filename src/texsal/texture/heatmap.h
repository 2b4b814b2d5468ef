// Per-face values as colours: a heat-map mesh for viewers (GLB/PLY).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "texsal/mesh/textured_mesh.h"
#include "texsal/texture/colormap.h"

namespace texsal {

enum class RangeMode {
  kMinMax,      ///< [min, max] of the values
  kPercentile,  ///< [1st, 99th] percentile: curvature-like features have a few extreme faces
  kFixed,       ///< HeatmapOptions::lo / hi
};

struct HeatmapOptions {
  Colormap colormap = Colormap::kTurbo;
  RangeMode range = RangeMode::kMinMax;
  float lo = 0.f, hi = 1.f;  ///< used with kFixed
};

/// Values mapped to [0,1] by the range (a constant map gives 0.5 everywhere). Returns the range
/// used.
std::array<float, 2> normalize_values(const std::vector<float>& values,
                                      const HeatmapOptions& options,
                                      std::vector<float>* normalized);

/// A copy of `mesh` with 3 vertices per face (faces in the same order) coloured by the face's
/// value, vertex colours in linear RGB (glTF COLOR_0), one untextured white material; UVs kept.
/// values.size() must equal the face count.
TexturedMesh make_heatmap_mesh(const TexturedMesh& mesh, const std::vector<float>& values,
                               const HeatmapOptions& options);

/// sRGB-encoded value in [0,1] to linear, and back.
float srgb_to_linear(float c);
float linear_to_srgb(float c);

}  // namespace texsal
