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
  /// Positions closer than this fraction of the bounding-box diagonal are merged (distance <=
  /// tolerance). 0 = exact equality only (+0 and -0 are equal).
  double relative_tolerance = 1e-7;
};

struct WeldResult {
  std::vector<int32_t> vertex_map;  ///< #V: original vertex -> welded vertex id in [0, num_welded)
  int32_t num_welded = 0;
  std::vector<int32_t> faces;  ///< #F x 3 welded vertex ids (the input faces remapped)
};

/// Welded ids are assigned in order of first occurrence, so a mesh without duplicates keeps its
/// vertex numbering (the network's conformance mesh relies on OBJ indices). Unreferenced vertices
/// still get ids.
///
/// Clustering is greedy in vertex order with one representative per cluster, the cluster's first
/// vertex: a vertex joins the closest representative within the tolerance (ties: the lower id), or
/// starts a new cluster. Merging is therefore never transitive: a line of points spaced just under
/// the tolerance becomes clusters of about two points, not one. Every vertex is within the
/// tolerance of its representative, which is the position topology and curvature use.
///
/// Throws InvalidInputError for a non-finite position or a face index out of range.
/// O(#V + #F) expected, however the vertices crowd: a uniform grid of tolerance-sized cells in a
/// hash map; a vertex probes only the cells its tolerance ball reaches (usually one), and a cell
/// holds a bounded number of representatives.
WeldResult weld_positions(const TexturedMesh& mesh, const WeldOptions& options = {});

}  // namespace texsal
