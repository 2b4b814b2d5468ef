// Face connectivity on welded positions: edge neighbours, boundary and non-manifold edges,
// connected components, and the 1/2/3-ring arrays of the published network
// (docs/reference-network.md sections 3.4 and 3.5). O(#V + #F): a hash grid for welding, a
// counting sort for the edge table (no O(#F^2) step anywhere).
#pragma once

#include <cstdint>
#include <vector>

#include "texsal/mesh/textured_mesh.h"
#include "texsal/mesh/weld.h"

namespace texsal {

enum class EdgeKind : uint8_t {
  kManifold = 0,     ///< shared by exactly two faces
  kBoundary = 1,     ///< used by one face (also every slot of a collapsed face, see Topology)
  kNonManifold = 2,  ///< used by three or more faces
};

/// Edges are undirected pairs of welded vertex ids; orientation is not checked (two faces using
/// an edge in the same direction are still manifold neighbours, as in trimesh).
///
/// Collapsed faces, whose welded corners repeat an id (v0 == v1, possibly after welding), have no
/// proper edges and take no part in adjacency: their three slots hold the face itself with kind
/// kBoundary, they are left out of the edge counts, and they never appear in another face's
/// neighbours or rings, so a zero-width sliver lying on an edge does not make it non-manifold.
/// They do join the component of the faces on their remaining edge (a, b), if there are any.
/// Faces with three distinct ids but zero area are ordinary faces here.
struct Topology {
  WeldResult weld;
  /// #F x 3 edge-adjacent faces, slot k = edge (c_k, c_{k+1 mod 3}) i.e. order v0v1, v1v2, v2v0.
  /// Across a boundary edge the slot holds the face itself (the published code's self-loop).
  /// Across a non-manifold edge it holds the lowest-index other face on that edge.
  std::vector<int32_t> edge_neighbors;
  std::vector<EdgeKind> edge_kinds;  ///< #F x 3, the kind of each face edge
  int64_t num_edges = 0;             ///< distinct undirected edges of the non-collapsed faces
  int64_t num_boundary_edges = 0;
  int64_t num_nonmanifold_edges = 0;
  int64_t num_collapsed_faces = 0;  ///< faces with a repeated welded vertex id
  /// #F connected-component id, 0-based, numbered in order of each component's lowest face.
  /// Faces are connected through any shared edge, manifold or not (not through a lone vertex).
  std::vector<int32_t> component;
  int32_t num_components = 0;

  int32_t num_faces() const { return static_cast<int32_t>(edge_neighbors.size() / 3); }
  /// Every face has three manifold neighbours: the published ring rule applies as is.
  bool is_closed_manifold() const {
    return num_boundary_edges == 0 && num_nonmanifold_edges == 0 && num_collapsed_faces == 0;
  }
};

/// Welds positions (weld.h), then builds the edge table. O(#V + #F). Throws what
/// weld_positions throws.
Topology build_topology(const TexturedMesh& mesh, const WeldOptions& weld = {});

/// The ring arrays (docs/reference-network.md 3.5), as multisets of endpoints of non-backtracking
/// walks of length 1, 2, 3 in the dual graph whose edges are the manifold edges.
///
/// Non-backtracking is defined by the edge a walk came through, not by face identity: at each face
/// the walk continues through the two other slots. Each row is the walk tree flattened: entry
/// 2j + b of ring2 extends walk j of ring1 through its b-th other slot (slot order), entry 2j + b
/// of ring3 extends walk j of ring2 likewise.
///
/// Padding rule for open and non-manifold meshes: a walk that would cross a boundary or
/// non-manifold edge stops at the face it is on, and that face is its endpoint for every
/// remaining step (both continuations of a stopped walk repeat it). Rows therefore always have
/// exactly 3 / 6 / 12 valid face ids; on a closed 2-manifold they equal the published rule exactly
/// as multisets (the rows are in walk order, which the network does not depend on: it takes a max
/// over each row), and ring1 equals edge_neighbors slot for slot. Two faces sharing two or three
/// edges (a two-face "pillow", where the published script breaks) still give full rows. O(#F).
struct Rings {
  std::vector<int32_t> ring1;  ///< #F x 3
  std::vector<int32_t> ring2;  ///< #F x 6
  std::vector<int32_t> ring3;  ///< #F x 12
};

Rings compute_rings(const Topology& topology);

}  // namespace texsal
