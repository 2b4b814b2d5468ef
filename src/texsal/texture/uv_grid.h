// The per-face 9x9 UV sampling grid of the published network (docs/reference-network.md 3.6) and
// texture colour statistics over it.
#pragma once

#include <cstdint>
#include <vector>

#include "texsal/mesh/textured_mesh.h"
#include "texsal/texture/sampling.h"

namespace texsal {

inline constexpr int kGridSize = 9;

/// #F x 9 x 9 x 3 floats: grid[f][i][j] = (X_i, Y_j, 0) in grid_sample coordinates x = 2u-1,
/// y = 2v-1, over the face's UV bounding box expanded to a centred square ("keep_aspect_ratio"):
/// X varies along i and Y along j. Faces without UVs get the grid of the point (0,0).
/// expand = false: the raw, non-square bounding box is sampled 9x9 (the paper's "w/o Grid Expand"
/// ablation, the published code's 'resize_to_square' alternative).
std::vector<float> compute_uv_grids(const TexturedMesh& mesh, bool expand = true);

/// Per-face texture colour variance over the 9x9 grid points (the grid's (u,v) = ((x+1)/2,
/// (y+1)/2)), sampled through the face's material (uv transform, wrap modes, base colour factor)
/// with `filter`. Colour space: sRGB-encoded RGB in [0,1] as stored in the image; the value is the
/// sum of the three channel variances (population variance over the 81 samples). Faces without an
/// image: 0.
std::vector<float> face_color_variance(const TexturedMesh& mesh, Filter filter = Filter::kBilinear);

}  // namespace texsal
