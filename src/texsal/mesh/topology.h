// Face connectivity on welded positions: edge neighbours, boundary and non-manifold edges,
// connected components, and the 1/2/3-ring arrays of the published network
// (../shared/REFERENCE_MODEL.md sections 3.4 and 3.5). O(#F) with hash maps.
#pragma once

#include <cstdint>
#include <vector>

#include "texsal/mesh/textured_mesh.h"
#include "texsal/mesh/weld.h"

namespace texsal {

enum class EdgeKind : uint8_t {
  kManifold = 0,     ///< shared by exactly two faces
  kBoundary = 1,     ///< used by one face
  kNonManifold = 2,  ///< used by three or more faces
};

struct Topology {
  WeldResult weld;
  /// #F x 3 edge-adjacent faces, slot k = edge (c_k, c_{k+1 mod 3}) i.e. order v0v1, v1v2, v2v0.
  /// Across a boundary edge the slot holds the face itself (the published code's self-loop).
  /// Across a non-manifold edge it holds the lowest-index other face on that edge.
  std::vector<int32_t> edge_neighbors;
  std::vector<EdgeKind> edge_kinds;  ///< #F x 3, the kind of each face edge
  int64_t num_edges = 0;             ///< distinct undirected edges
  int64_t num_boundary_edges = 0;
  int64_t num_nonmanifold_edges = 0;
  std::vector<int32_t> component;    ///< #F connected-component id (edge adjacency), 0-based
  int32_t num_components = 0;

  int32_t num_faces() const { return static_cast<int32_t>(edge_neighbors.size() / 3); }
  bool is_closed_manifold() const { return num_boundary_edges == 0 && num_nonmanifold_edges == 0; }
};

Topology build_topology(const TexturedMesh& mesh, const WeldOptions& weld = {});

/// The ring arrays (REFERENCE_MODEL.md 3.5), as multisets of endpoints of non-backtracking walks of
/// length 1, 2, 3 in the dual graph whose edges are the manifold edges.
///
/// Padding rule for open and non-manifold meshes: a walk that would cross a boundary or
/// non-manifold edge stops at the face it is on, and that face is its endpoint for every
/// remaining step. Rows therefore always have exactly 3 / 6 / 12 entries; on a closed 2-manifold
/// they equal the published rule exactly as multisets. Row order is walk order (slot order at each
/// face), which the network does not depend on (it takes a max over each row).
struct Rings {
  std::vector<int32_t> ring1;  ///< #F x 3
  std::vector<int32_t> ring2;  ///< #F x 6
  std::vector<int32_t> ring3;  ///< #F x 12
};

Rings compute_rings(const Topology& topology);

}  // namespace texsal
