// Welding of duplicated positions for topology.
//
// glTF and many exporters split vertices at UV seams and normal creases, so connectivity must be
// taken on welded positions. Only exact or near-exact duplicates are merged (within
// `relative_tolerance` x bounding-box diagonal): distinct surfaces that merely touch at a larger
// distance stay apart. O(#V) expected, with a hash grid.
#pragma once

#include <cstdint>
#include <vector>

#include "texsal/mesh/textured_mesh.h"

namespace texsal {

struct WeldOptions {
  /// Positions closer than this fraction of the bounding-box diagonal are merged. 0 = exact only.
  double relative_tolerance = 1e-7;
};

struct WeldResult {
  std::vector<int32_t> vertex_map;  ///< #V: original vertex -> welded vertex id in [0, num_welded)
  int32_t num_welded = 0;
  std::vector<int32_t> faces;       ///< #F x 3 welded vertex ids
};

/// Welded ids are assigned in order of first occurrence, so a mesh without duplicates keeps its
/// vertex numbering. Unreferenced vertices still get ids.
WeldResult weld_positions(const TexturedMesh& mesh, const WeldOptions& options = {});

}  // namespace texsal
